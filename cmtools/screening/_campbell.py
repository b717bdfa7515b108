"""Campbell diagram and resonance screening: exact crossings of excitation lines and modes.

Every excitation line is ``f = s * n`` (``s`` in Hz per rpm of the reference shaft), so line
``s`` meets natural frequency ``f_n`` at exactly ``n* = f_n / s``: no speed grid is involved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.screening._coupling import coupling_rule
from cmtools.screening._excitations import (
    DEFAULT_KINDS, Excitation, excitation_lines, excitations_frame,
)
from cmtools.screening._margins import resolve_margin
from cmtools.screening._model import model_modes
from cmtools.screening._modes import ModeSet, as_mode_set
from cmtools.screening._risk import Risk, assess_crossing

__all__ = ["Crossing", "CampbellResult", "campbell", "parse_speed_range"]


@dataclass(frozen=True)
class Crossing:
    """One excitation line meeting one natural frequency.

    Attributes
    ----------
    excitation, alias, kind, source : str
        The excitation line (see :class:`Excitation`).
    harmonic : float
    slope_hz_per_rpm : float
        Units: Hz per rpm of the reference shaft.
    mode : int
        Mode number (1-based, as the source numbers them).
    mode_label : str
    natural_frequency_hz : float
        Units: Hz.
    crossing_speed_rpm : float
        Exact crossing speed ``f_n / slope``. Units: rpm.
    in_operating_range : bool
        ``cut_in < n* < cut_out`` (strict).
    in_margin_range : bool
        ``(1 - m) cut_in <= n* <= (1 + m) cut_out``.
    separation_from_range_pct : float
        How far the crossing lies outside the operating range, relative to the nearer end:
        ``100 (cut_in - n*) / cut_in`` below it, ``100 (n* - cut_out) / cut_out`` above it,
        0 inside. The crossing satisfies a margin ``m`` when this exceeds ``100 m``. Units: %.
    separation_at_rated_pct : float
        ``100 (f_line(rated) - f_n) / f_n``: positive when the line is above the mode at
        rated speed. Units: %.
    nearest_approach_hz : float
        Smallest ``|f_line(n) - f_n|`` over the operating range (0 inside it). Units: Hz.
    nearest_approach_pct : float
        The same relative to ``f_n``. Units: %.
    nearest_approach_speed_rpm : float
        Where the nearest approach occurs. Units: rpm.
    """

    excitation: str
    alias: str
    kind: str
    source: str
    harmonic: float
    slope_hz_per_rpm: float
    mode: int
    mode_label: str
    natural_frequency_hz: float
    crossing_speed_rpm: float
    in_operating_range: bool
    in_margin_range: bool
    separation_from_range_pct: float
    separation_at_rated_pct: float
    nearest_approach_hz: float
    nearest_approach_pct: float
    nearest_approach_speed_rpm: float


def _frame(items, cls) -> pd.DataFrame:
    cols = [f.name for f in fields(cls)]
    df = pd.DataFrame([{c: getattr(it, c) for c in cols} for it in items], columns=cols)
    if "targets" in df.columns:
        df["targets"] = df["targets"].map(lambda t: "+".join(t))
    return df


@dataclass(frozen=True)
class CampbellResult:
    """Crossings of every excitation line with every natural frequency, and their risk.

    Attributes
    ----------
    drivetrain : Drivetrain
    excitations : tuple of Excitation
    modes : ModeSet
    speed_range_rpm : (float, float)
        The speeds searched for crossings. Units: rpm.
    operating_range_rpm : (float, float)
        Cut-in and cut-out. Units: rpm.
    rated_rpm : float
        Units: rpm.
    margin : float
        Separation margin as a fraction.
    margin_source : str
        Where the margin comes from.
    margin_range_rpm : (float, float)
        Operating range widened by the margin. Units: rpm.
    crossings : tuple of Crossing
        Every crossing inside ``speed_range_rpm``, by natural frequency then speed.
    risks : tuple of Risk
        One verdict per crossing, in the same order.
    thresholds : dict
        ``strain_energy_share`` and ``kinetic_energy_share`` thresholds (fractions).
    notes : tuple of str
    """

    drivetrain: object
    excitations: tuple
    modes: ModeSet
    speed_range_rpm: tuple
    operating_range_rpm: tuple
    rated_rpm: float
    margin: float
    margin_source: str
    margin_range_rpm: tuple
    crossings: tuple
    risks: tuple
    thresholds: dict
    notes: tuple = field(default_factory=tuple)

    def to_frame(self, table: str = "crossings") -> pd.DataFrame:
        """The crossings (``table="crossings"``), risks (``"risks"``) or lines (``"excitations"``).

        Returns
        -------
        pandas.DataFrame
            One row per crossing / verdict / excitation line; columns as the dataclass
            fields (frequencies in Hz, speeds in rpm, margins in %).
        """
        if table == "crossings":
            return _frame(self.crossings, Crossing)
        if table == "risks":
            return _frame(self.risks, Risk)
        if table == "excitations":
            return excitations_frame(list(self.excitations))
        raise field_error("table", "must be 'crossings', 'risks' or 'excitations'", table)

    def risk_frame(self) -> pd.DataFrame:
        """Shortcut for ``to_frame("risks")``."""
        return self.to_frame("risks")

    def verdicts(self, verdict: str) -> list[Risk]:
        """The risks with a given verdict (``risk``, ``low``, ``unassessed``, ``clear``)."""
        return [r for r in self.risks if r.verdict == verdict]

    def lines_frame(self, speeds_rpm=None, n_speeds: int = 500) -> pd.DataFrame:
        """Excitation frequencies on a speed grid (long format) for plots or export.

        Parameters
        ----------
        speeds_rpm : array-like, optional
            Speeds. Units: rpm. Default: ``n_speeds`` points over ``speed_range_rpm``.
        n_speeds : int

        Returns
        -------
        pandas.DataFrame
            Columns ``excitation, speed_rpm, frequency_hz``.
        """
        s = (np.linspace(*self.speed_range_rpm, n_speeds) if speeds_rpm is None
             else np.asarray(speeds_rpm, dtype=float))
        slopes = np.array([e.slope_hz_per_rpm for e in self.excitations])
        return pd.DataFrame({
            "excitation": np.repeat([e.name for e in self.excitations], len(s)),
            "speed_rpm": np.tile(s, len(slopes)),
            "frequency_hz": (slopes[:, None] * s[None, :]).ravel(),
        })

    def plot(self, ax=None, *, yscale: str | None = None, label_lines: bool = True,
             max_mode_labels: int = 40):
        """Draw the Campbell diagram (imports matplotlib lazily).

        Lines, natural frequencies, the operating range shaded (and the margin range),
        crossings marked, risks highlighted and labelled.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        yscale : {"linear", "log"}, optional
            Default: log when the natural frequencies span more than a factor 30.
        label_lines : bool
            Label every line at the right edge (labels are spread so they do not overlap).
        max_mode_labels : int
            Label at most this many natural frequencies.

        Returns
        -------
        matplotlib Axes
        """
        from cmtools.screening._plot import plot_campbell

        return plot_campbell(self, ax=ax, yscale=yscale, label_lines=label_lines,
                             max_mode_labels=max_mode_labels)


def parse_speed_range(value) -> tuple[float, float]:
    """Validate a speed range given as ``(low, high)`` or ``"low:high"``. Units: rpm.

    Raises
    ------
    InputError
        Not two numbers, negative, non-finite, empty (low == high) or reversed.
    """
    raw = value
    if isinstance(value, str):
        parts = value.split(":")
        if len(parts) != 2:
            raise field_error("speed_range_rpm", "must be LOW:HIGH in rpm", raw)
        value = parts
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise field_error("speed_range_rpm", "must be two speeds (low, high) in rpm", raw) \
            from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0:
        raise field_error("speed_range_rpm", "must be finite, non-negative speeds", raw)
    if lo == hi:
        raise field_error("speed_range_rpm", "must not be empty (low < high)", raw)
    if lo > hi:
        raise field_error("speed_range_rpm", "must be (low, high) with low < high, not reversed",
                          raw)
    return lo, hi


def _threshold(name: str, v) -> float:
    if isinstance(v, bool):
        raise field_error(name, "must be a fraction in [0, 1]", v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise field_error(name, "must be a fraction in [0, 1]", v) from None
    if not 0 <= x <= 1:
        raise field_error(name, "must be a fraction in [0, 1]", v)
    return x


def _crossing(e: Excitation, modes: ModeSet, j: int, op, margin_range, rated) -> Crossing:
    f = float(modes.frequencies_hz[j])
    n_star = f / e.slope_hz_per_rpm
    lo, hi = op
    n_near = min(max(n_star, lo), hi)
    gap = abs(e.slope_hz_per_rpm * n_near - f)
    return Crossing(
        excitation=e.name, alias=e.alias, kind=e.kind, source=e.source, harmonic=e.harmonic,
        slope_hz_per_rpm=e.slope_hz_per_rpm, mode=modes.orders[j],
        mode_label=modes.labels[j], natural_frequency_hz=f, crossing_speed_rpm=n_star,
        in_operating_range=bool(lo < n_star < hi),
        in_margin_range=bool(margin_range[0] <= n_star <= margin_range[1]),
        separation_from_range_pct=(100.0 * (lo - n_star) / lo if n_star < lo else
                                   100.0 * (n_star - hi) / hi if n_star > hi else 0.0),
        separation_at_rated_pct=100.0 * (e.slope_hz_per_rpm * rated - f) / f,
        nearest_approach_hz=gap, nearest_approach_pct=100.0 * gap / f,
        nearest_approach_speed_rpm=n_near,
    )


def campbell(drivetrain, natural_frequencies_or_modes=None, speed_range_rpm=None,
             margin=0.05, *, kinds=DEFAULT_KINDS, shaft_harmonics: int = 3,
             mesh_harmonics: int = 3, sidebands: int = 0, detail_lines: bool = False,
             include=None, exclude=None, strain_threshold: float = 0.10,
             kinetic_threshold: float = 0.10, acts_on: dict | None = None
             ) -> CampbellResult:
    """Campbell diagram of every excitation line against every natural frequency, with risk.

    Parameters
    ----------
    drivetrain : Drivetrain or str
        A description, or a preset name / TOML path for :func:`load_drivetrain`.
    natural_frequencies_or_modes : sequence of float, DataFrame, ModeSet or modal result
        (a) natural frequencies without shapes (Units: Hz): every crossing near the operating
        range is ``unassessed``; or (b) a modal result with energy shares (see
        :mod:`cmtools.screening._modes` for the protocol). None: the modes of the
        drivetrain's dynamic model.
    speed_range_rpm : (float, float) or "low:high", optional
        Speeds searched for crossings. Units: rpm of the reference shaft. Default: the
        operating range widened by the margin.
    margin : float or str
        Separation margin as a fraction (0.05 = 5 %) or a preset name of
        :data:`MARGIN_PRESETS` (``gl2010`` 5 %, ``dnv`` 10 %, ``api684`` 10 %).
    kinds, shaft_harmonics, mesh_harmonics, sidebands, detail_lines, include, exclude
        Which excitation lines to screen (see :func:`excitation_lines`). Default: rotor 1P,
        2P, 3P, 6P; 1X-3X of every shaft; 1X-3X of every mesh; planet-pass.
    strain_threshold : float
        Share (fraction) of a mode's strain energy in a stage's meshes at or above which a
        mesh-excited crossing is a risk.
    kinetic_threshold : float
        Share (fraction) of a mode's kinetic energy in the components a rotor or shaft line
        acts on at or above which the crossing is a risk.
    acts_on : dict, optional
        Override which components/elements an excitation couples through
        (see :func:`cmtools.screening._coupling.coupling_target`).

    Returns
    -------
    CampbellResult

    Raises
    ------
    InputError
        Bad speed range, margin, threshold or natural frequencies; a drivetrain without an
        operating range when no speed range is given.

    Notes
    -----
    A line of slope ``s`` (Hz/rpm) meets ``f_n`` at ``n* = f_n / s`` exactly. The margin
    widens the operating range in speed, ``[(1 - m) n_in, (1 + m) n_out]``, the reading of
    API 617/684 ("at least 10 % below any operating speed or above the maximum"). The
    frequency-domain reading (``|f_line - f_n| >= m f_n`` over the range) is equivalent to
    ``n* < n_in / (1 + m)`` or ``n* > n_out / (1 - m)``: slightly wider (5 %: 1000.0 instead
    of 997.5 rpm below 1050, 2000.0 instead of 1995 above 1900); pass a larger ``margin``
    for it. ``separation_from_range_pct`` gives the distance of each crossing from the
    operating range, so either reading can be applied to the table.

    Examples
    --------
    >>> res = campbell("zhang2017-2mw", [1.64], kinds=("rotor",))
    >>> [(c.excitation, round(c.crossing_speed_rpm, 1), c.in_operating_range)
    ...  for c in res.crossings]
    [('rotor.6p', 1890.0, True)]
    """
    if isinstance(drivetrain, str):
        from cmtools.drivetrain import load_drivetrain
        drivetrain = load_drivetrain(drivetrain)
    m, margin_source = resolve_margin(margin)
    strain_threshold = _threshold("strain_threshold", strain_threshold)
    kinetic_threshold = _threshold("kinetic_threshold", kinetic_threshold)
    user_range = parse_speed_range(speed_range_rpm) if speed_range_rpm is not None else None
    notes = []
    op_obj = drivetrain.operating
    if op_obj is not None:
        op = (float(op_obj.cut_in_rpm), float(op_obj.cut_out_rpm))
        rated = float(op_obj.rated_rpm)
    elif user_range is not None:
        op, rated = user_range, 0.5 * (user_range[0] + user_range[1])
        notes.append("the drivetrain has no operating range: the speed range is used as the "
                     "operating range and its middle as rated speed")
    else:
        raise InputError("speed_range_rpm: must be given when the drivetrain has no "
                         "operating range, got None")
    margin_range = ((1 - m) * op[0], (1 + m) * op[1])
    search = user_range if user_range is not None else margin_range
    if natural_frequencies_or_modes is None:
        natural_frequencies_or_modes = model_modes(drivetrain)
    modes = as_mode_set(natural_frequencies_or_modes)
    notes.extend(modes.notes)
    excitations = excitation_lines(
        drivetrain, kinds=kinds, shaft_harmonics=shaft_harmonics,
        mesh_harmonics=mesh_harmonics, sidebands=sidebands, detail_lines=detail_lines,
        include=include, exclude=exclude)

    slopes = np.array([e.slope_hz_per_rpm for e in excitations])
    n_star = modes.frequencies_hz[None, :] / slopes[:, None]            # lines x modes
    ii, jj = np.nonzero((n_star >= search[0]) & (n_star <= search[1]))
    order = np.lexsort((n_star[ii, jj], jj))
    margin_text = (f"operating {op[0]:g}-{op[1]:g} rpm widened by {100 * m:g} %, "
                   f"{margin_source.split(':')[0]}")
    target = coupling_rule(drivetrain, acts_on)
    crossings, risks = [], []
    for k in order:
        i, j = int(ii[k]), int(jj[k])
        c = _crossing(excitations[i], modes, j, op, margin_range, rated)
        crossings.append(c)
        risks.append(assess_crossing(
            c, excitations[i], modes, j, target(excitations[i]), margin_range_rpm=margin_range,
            margin_text=margin_text, strain_threshold=strain_threshold,
            kinetic_threshold=kinetic_threshold))
    return CampbellResult(
        drivetrain=drivetrain, excitations=tuple(excitations), modes=modes,
        speed_range_rpm=search, operating_range_rpm=op, rated_rpm=rated, margin=m,
        margin_source=margin_source, margin_range_rpm=margin_range,
        crossings=tuple(crossings), risks=tuple(risks),
        thresholds={"strain_energy_share": strain_threshold,
                    "kinetic_energy_share": kinetic_threshold},
        notes=tuple(notes))
