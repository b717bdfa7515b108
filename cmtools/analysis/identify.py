"""Frequency identification: peaks of a record's spectrum matched to the kinematic lines.

``identify(record, drivetrain, channel=..., speed_rpm=...)`` computes one spectrum of a
channel (``method``: plain FFT, wavelet-packet node spectra, envelope spectrum, or order
spectrum), detects its peaks against the local noise floor, and matches every peak to the
lines of :func:`cmtools.kinematics.frequency_table` at the record's speed.

Matching
--------
A line ``f`` matches a peak within the tolerance
``tol(f) = hypot(resolution_tolerance_bins * resolution_hz, speed_tolerance * f)``: the
spectral resolution plus the speed uncertainty (every line is proportional to speed; the
default ``speed_tolerance = 0.02`` accepts a nominal speed 1.5 % off plus rolling slip of
bearings). Before matching, the speed is refined from the peaks that shaft, rotor and mesh
lines explain (:func:`refine_speed`; never from envelope peaks); speed-locked lines are then
matched within the refined speed's uncertainty (at most ``REFINED_SPEED_TOLERANCE``, 0.2 %)
while bearing lines keep ``speed_tolerance`` until their family's slip is fitted.

Speed
-----
The speed is the argument, else ``record.metadata["speed_rpm"]``, else the mean of the
record's speed channel (converted to the reference shaft). A speed channel bounds the
refinement to its mean +- 3 sd; after refinement the speed-locked lines take
``locked_tolerance`` = 3 standard errors of the refined speed (10 ppm .. 0.2 %,
``details["locked_tolerance"]``). When the channel's 10-90 % speed range smears the highest
mesh fundamental over more than a bin, the fft method becomes the order method
(``speed_varies``). Warnings and their thresholds: :mod:`cmtools.analysis._speed`.

Families beyond the kinematic table
-----------------------------------
Mesh harmonics up to :data:`MAX_MESH_HARMONICS` and two-mesh combination tones (kind
``combination``) are hypothesis families whose collective chance probability gates them
(:mod:`cmtools.analysis._combinations`, ``Identification.family_evidence``); bearing
families fit one slip factor each (:func:`_fit_slips`); load-modulation skirts are tested
against the record's load channel (:mod:`cmtools.analysis._skirt`, kind ``load``); wavelet
node-spectrum images are named ``image:<source>`` (kind ``image``).

Which line names a peak
-----------------------
Lines at the very frequency of a line with a higher prior are aliases and no candidates
(the 32nd order of a 32-tooth gear's shaft *is* its mesh; the planet pass of three planets
is the rotor's 3P). Every other line ``j`` within tolerance scores
``prior(kind, order) * closeness * (1 - p_j) * gate_j``, and a greedy one-to-one assignment
by score decides (one line explains at most one peak). The prior puts mesh and shaft lines
before bearing lines, sidebands last, and fades high orders (shaft and rotor: ``0.85`` per
order above 3; mesh: ``0.9``), so a mesh wins over a shaft harmonic at the same place and a
low order over a high one; ``gate_j`` (below) puts lines that their family supports before
isolated ones. The gates depend on the assignment: it starts with every gated line
unsupported and is repeated until the gates settle (at most 6 rounds).

Confidence (0..1)
-----------------
For the peak ``i`` assigned to line ``j``::

    c_ij = closeness * strength * uniqueness * gate_j * (1 - p_eff)
    confidence = 1 - (1 - c_ij) * 2 ** -(k_j * closeness)

- ``closeness = exp(-2 (error / tol)^2)``: 1 on the line, 0.14 at the tolerance edge;
- ``strength = 1 - 0.5 * min_snr / snr``: 0.5 at the detection threshold, -> 1 for strong peaks;
- ``uniqueness = score of the chosen line / sum of the scores of all lines that fit``;
- ``p_j``, the chance coincidence: the probability that a peak at a random frequency near
  ``f_j`` falls within the tolerance of *any* line of the same kind group (rotation lines --
  shaft and rotor orders, planet lines -- are one group; mesh, bearing and sideband lines
  one group each), the local line density times the window widths::

      p_j = 1 - exp(-sum_{k in group, f_k in window} 2 tol_k / width(window)),
      window = [max(0, f_j - W), f_j + W],  W = max(0.1 f_j, 20 tol_j)

  e.g. about 0.25 for a shaft1 harmonic near 43 Hz of the 1.45 Hz shaft of
  ``srikanth2016``, 0.04-0.1 for its mesh lines;
- ``gate_j``: 1, or :data:`UNSUPPORTED_FACTOR` (0.2, never reported at the default
  threshold) for a line its family does not support: a shaft or rotor harmonic of order
  >= 4 needs its 1x and 2x matched and, above 5x, half of the lower orders too (a comb, not
  an isolated high order); a mesh harmonic of order >= 4 needs one of the mesh's 1x-3x; a
  bearing-defect harmonic (2x, 3x) needs the defect line's 1x; a sideband needs its carrier. "Matched" here: assigned with ``c >= reporting_threshold / 2``;
- ``S_j``, the family support: the other matches of the family (harmonics of the same
  source; a carrier and its sidebands) with ``c >= reporting_threshold / 2`` whose
  relative error ``error / f`` agrees with the line's within
  ``hypot(res / f_j, res / f_m, 0.002)`` (a family shares one speed and one rolling slip:
  bearing "harmonics" 1 % apart in slip are chance hits), only for lines with ``gate_j = 1``; ``k_j = min(|S_j|, 2)``. The line and its ``k_j`` least certain
  supporters (highest ``p_m``) all being chance hits has probability
  ``p_eff = p_j * prod p_m`` (``p_eff = p_j`` without support),
  and the raise ``2 ** -(k_j * closeness)`` halves the remaining doubt per supporting line,
  less so for a peak near the edge of the tolerance.

``p_coincidence`` (``p_eff``) and ``family_support`` (``k_j``) are columns of the peaks
table. Matches with ``confidence >= reporting_threshold`` (default
:data:`REPORTING_THRESHOLD` = 0.5: an isolated line needs e.g. closeness 0.8 and SNR 5x the
threshold with ``p <= 0.3``; a line with family support passes with less) are reported as
explained; every other peak is listed as unexplained (its best line stays in ``match``
as a tentative name, with its low confidence). Natural-
frequency candidates are the broad peaks (resonance humps, not lines) of a smoothed Welch
spectrum that no line explains, with their half-power damping ratio.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from cmtools._json import frame_rows
from cmtools.errors import field_error

from ._checks import as_positive, as_signal
from ._coincidence import (UNSUPPORTED_FACTOR, SupportRules, aliases, coincidence_probability,
                           family_support)
from ._plot import axes, unit_label
from ._combinations import (COMBINATION_PRIOR, combination_lines, combination_products,
                            family_evidence, family_keys)
from ._natural import natural_frequency_candidates
from ._bearing import (BEARING_CHANCE_MAX, KURTOGRAM_MAX_SAMPLES, SQUARED_ENVELOPE,
                       _defect_band_hz, _envelope_lines, _fit_slips, bearing_families,
                       family_chance)
from ._consistency import MISMATCH_RATIO, _stage_check
from ._images import _name_packet_images, _packet_images, _subset_peaks
from ._skirt import ModulationSpectrum, explain_skirts
from ._speed import MIN_REVOLUTIONS, slowest_shaft_hz, speed_evidence, warning
from .bearing_envelope import BearingEnvelope, bearing_path
from .envelope import envelope_spectrum
from ._order_path import _order_method
from .peaks import DEFAULT_MIN_SNR, find_peaks
from .spectrum import Spectrum, _decimate_for_plot, amplitude_spectrum
from .wavelet import node_spectra

__all__ = ["Identification", "identify", "match_peaks", "line_tolerance", "bearing_families", "refine_speed", "combination_products",
           "natural_frequency_candidates", "REPORTING_THRESHOLD", "UNSUPPORTED_FACTOR",
           "REFINED_SPEED_TOLERANCE", "METHODS"]

#: default confidence from which a match is reported as an explanation of the peak
REPORTING_THRESHOLD = 0.5
METHODS = ("fft", "wavelet", "envelope", "order")
#: prior weight of a line kind when several lines fit one peak (shaft and mesh lines are
#: always present in drivetrain vibration; bearing-defect lines need more evidence)
_PRIOR = {"shaft": 1.0, "rotor": 1.0, "mesh": 1.0, "planet": 0.8, "bearing": 0.7, "sideband": 0.5,
          "combination": COMBINATION_PRIOR}
#: kinds locked to the shaft speed (no slip): tolerance shrinks once the speed is refined
_LOCKED = ("shaft", "rotor", "mesh", "planet", "combination")
#: relative tolerance of speed-locked lines after the speed was refined from the peaks
REFINED_SPEED_TOLERANCE = 0.002
#: smallest relative tolerance of speed-locked lines (a line's frequency is the record's mean
#: speed times its order; 10 ppm is 0.01 Hz at 1 kHz)
MIN_LOCKED_TOLERANCE = 1e-5
#: mesh harmonics searched at most (enough for a 25 Hz mesh to reach 1 kHz)
MAX_MESH_HARMONICS = 50
_HARM = re.compile(r"\.(\d+)[xp]$")

PEAK_COLUMNS = ["frequency_hz", "amplitude", "snr", "match", "kind", "harmonic", "line_frequency_hz",
                "error_hz", "tolerance_hz", "confidence", "explained", "family", "damping_ratio",
                "tone_like", "p_coincidence", "family_support"]


@dataclass(eq=False)
class Identification:
    """Result of :func:`identify`.

    Attributes
    ----------
    peaks : pandas.DataFrame
        One row per peak (strongest first): ``frequency_hz`` (Hz), ``amplitude`` (channel
        unit), ``snr``, ``match`` (line name or None), ``kind``, ``harmonic``,
        ``line_frequency_hz``, ``error_hz`` (peak - line, Hz), ``tolerance_hz``,
        ``confidence`` (0..1, see the module notes), ``explained``
        (``confidence >= reporting_threshold``), ``family``, ``damping_ratio``, ``tone_like``,
        ``p_coincidence`` (chance that a random peak fits a line of that kind there, with
        the family's support folded in) and ``family_support`` (supporting matches, 0-2).
    spectrum : Spectrum
        The spectrum searched (Hz axis; for ``method="order"`` converted to Hz at the mean
        speed).
    lines : pandas.DataFrame
        The kinematic table used (:func:`cmtools.kinematics.frequency_table`).
    speed_rpm : float
        Speed of the reference shaft the lines were computed at, rpm.
    method, channel : str
    reporting_threshold : float
    harmonic_families, sideband_families : pandas.DataFrame
        Matched families: a source with >= 2 harmonics; a carrier with its sidebands.
    natural_frequency_candidates : pandas.DataFrame
        Broad peaks of the smoothed spectrum no line explains, with half-power damping
        (:func:`natural_frequency_candidates`).
    combinations : pandas.DataFrame
        Unexplained peaks that lie at a sum or difference of two explained lines (or of an
        explained line and a slow modulator: rotor, planet or shaft 1X lines), e.g. the
        intermodulation of two meshes: ``frequency_hz, a, b, operation, combination_hz,
        error_hz`` (:func:`combination_products`). Tentative: the peaks stay unexplained.
    """

    peaks: pd.DataFrame
    spectrum: Spectrum
    lines: pd.DataFrame
    speed_rpm: float
    method: str
    channel: str
    reporting_threshold: float
    harmonic_families: pd.DataFrame
    sideband_families: pd.DataFrame
    details: dict = field(default_factory=dict)

    @property
    def matched(self) -> pd.DataFrame:
        """Peaks explained by a kinematic line (confidence >= threshold)."""
        return self.peaks[self.peaks["explained"]].reset_index(drop=True)

    @property
    def unexplained(self) -> pd.DataFrame:
        """Peaks no line explains with enough confidence."""
        return self.peaks[~self.peaks["explained"]].reset_index(drop=True)

    natural_frequency_candidates: pd.DataFrame = field(default_factory=pd.DataFrame)
    combinations: pd.DataFrame = field(default_factory=pd.DataFrame)
    warnings: list = field(default_factory=list)
    family_evidence: pd.DataFrame = field(default_factory=pd.DataFrame)
    bearing_families: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: the bearing path's result on this channel (:class:`BearingEnvelope`): for
    #: ``method="envelope"``, and beside other methods with ``bearing_envelope=True``
    envelope: BearingEnvelope | None = None

    def lines_found(self, name_pattern: str) -> pd.DataFrame:
        """Explained peaks whose line name matches a regular expression."""
        m = self.matched
        return m[m["match"].fillna("").str.contains(name_pattern, regex=True)].reset_index(drop=True)

    def to_frame(self) -> pd.DataFrame:
        """The peaks table."""
        return self.peaks.copy()

    def to_dict(self) -> dict:
        """JSON-ready summary: settings, peaks, families."""
        return {"method": self.method, "channel": self.channel, "speed_rpm": self.speed_rpm,
                "resolution_hz": self.spectrum.resolution_hz,
                "reporting_threshold": self.reporting_threshold,
                "peaks": frame_rows(self.peaks), "harmonic_families": frame_rows(self.harmonic_families),
                "natural_frequency_candidates": frame_rows(self.natural_frequency_candidates),
                "combinations": frame_rows(self.combinations),
                "sideband_families": frame_rows(self.sideband_families),
                "family_evidence": frame_rows(self.family_evidence),
                "bearing_families": frame_rows(self.bearing_families),
                "warnings": [dict(w) for w in self.warnings],
                "envelope": None if self.envelope is None else self.envelope.to_dict(), **{
                    k: v for k, v in self.details.items() if isinstance(v, (int, float, str, list))}}

    def plot(self, ax=None, *, fmax_hz: float | None = None, annotate: int = 12):
        """Spectrum with explained peaks labelled by line name and unexplained peaks marked."""
        ax = axes(ax)
        s = self.spectrum
        top = fmax_hz or float(np.nanmax(self.peaks["frequency_hz"]) * 1.2 if len(self.peaks) else s.frequency_hz[-1])
        m = s.frequency_hz <= top
        f, v = _decimate_for_plot(s.frequency_hz[m], s.values[m], 100_000)
        ax.plot(f, v, lw=0.7, color="0.35", label=f"{self.method} spectrum, {self.channel}")
        pk = self.peaks[self.peaks["frequency_hz"] <= top]
        ex, un = pk[pk["explained"]], pk[~pk["explained"]]
        ax.plot(ex["frequency_hz"], ex["amplitude"], "o", ms=5, mfc="none", color="C2",
                label=f"explained (confidence >= {self.reporting_threshold:g}), n = {len(ex)}")
        ax.plot(un["frequency_hz"], un["amplitude"], "x", ms=5, color="C3",
                label=f"unexplained, n = {len(un)}")
        shown = ex.nlargest(annotate, "amplitude").sort_values("frequency_hz")
        for rank, (_, r) in enumerate(shown.iterrows()):
            ax.annotate(f"{r['match']}\n{r['frequency_hz']:.4g} Hz", (r["frequency_hz"], r["amplitude"]),
                        xytext=(0, 10 + 14 * (rank % 3)), textcoords="offset points", ha="center",
                        fontsize=7, arrowprops={"arrowstyle": "-", "lw": 0.5})
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(unit_label("amplitude (peak)", s.unit))
        ax.set_title(f"{self.speed_rpm:.6g} rpm", fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
        return ax


def _prior(kind: str, harmonic) -> float:
    """Prior weight of a line: high shaft harmonics fade (0.85 per harmonic above 3) so that a
    mesh at Z x shaft speed is named a mesh, not the Z-th shaft harmonic."""
    p = _PRIOR.get(kind, 0.8)
    h = int(harmonic) if harmonic is not None and not pd.isna(harmonic) else 1
    if kind in ("shaft", "rotor") and h > 3:
        p *= max(0.85 ** (h - 3), 0.01)
    elif kind == "mesh" and h > 3:
        p *= 0.9 ** (h - 3)
    elif kind == "bearing" and h > 1:
        p *= 0.9
    return p


def _family(name: str, kind: str, carrier, source=None) -> str:
    if kind == "combination" and isinstance(source, str):
        return source
    if kind == "sideband" and isinstance(carrier, str):
        return _HARM.sub("", carrier)
    return _HARM.sub("", name)


def line_tolerance(lines: pd.DataFrame, *, resolution_hz: float, speed_tolerance: float,
                   resolution_tolerance_bins: float = 1.0,
                   locked_tolerance: float | None = None) -> np.ndarray:
    """Matching tolerance of every line, Hz: ``hypot(bins * resolution, rel * f)`` with ``rel``
    the speed tolerance, or ``locked_tolerance`` for speed-locked lines once it is known."""
    lf = lines["frequency_hz"].to_numpy(float)
    kinds = lines["kind"].to_numpy()
    names = lines["name"].to_numpy()
    carriers = lines["carrier"].to_numpy() if "carrier" in lines else np.full(len(lines), None)
    rel = np.full(len(lf), float(speed_tolerance))
    if locked_tolerance is not None:
        locked = np.isin(kinds, _LOCKED)
        if "carrier" in lines:  # sidebands of locked carriers by locked modulations
            kind_of = dict(zip(names, kinds))
            mods = lines["modulation"].to_numpy() if "modulation" in lines else carriers
            locked |= np.array([k == "sideband" and kind_of.get(c) in _LOCKED and kind_of.get(m) in _LOCKED
                                for k, c, m in zip(kinds, carriers, mods)])
        rel[locked] = locked_tolerance
    tol = np.hypot(resolution_tolerance_bins * resolution_hz, rel * lf)
    return tol


def match_peaks(peaks, lines: pd.DataFrame, *, resolution_hz: float, speed_tolerance: float = 0.02,
                resolution_tolerance_bins: float = 1.0, min_snr: float = DEFAULT_MIN_SNR,
                reporting_threshold: float = REPORTING_THRESHOLD,
                locked_tolerance: float | None = None, band_hz=None) -> pd.DataFrame:
    """Match detected peaks to kinematic lines (see the module notes for the rules).

    Parameters
    ----------
    peaks : Peaks
        From :func:`find_peaks` (frequencies in Hz).
    lines : pandas.DataFrame
        ``name, kind, harmonic, frequency_hz, carrier`` (a frequency table at one speed).
    resolution_hz : float
        Spectral resolution, Hz.
    speed_tolerance : float
        Relative speed uncertainty (0.02 = 2 %).
    resolution_tolerance_bins : float
        Resolution part of the tolerance, in resolution bins.
    locked_tolerance : float, optional
        Relative tolerance of speed-locked lines (shaft, rotor, mesh, planet and their
        sidebands) once the speed is known precisely; bearing lines keep
        ``speed_tolerance`` (rolling slip).

    Returns
    -------
    pandas.DataFrame
        The peaks table (columns :data:`PEAK_COLUMNS`).
    """
    fpk = np.asarray(peaks.frequency_hz, float)
    snr = np.asarray(peaks.snr, float)
    lf = lines["frequency_hz"].to_numpy(float)
    kinds = lines["kind"].to_numpy()
    harm = lines["harmonic"].to_numpy()
    names = lines["name"].to_numpy()
    carriers = lines["carrier"].to_numpy() if "carrier" in lines else np.full(len(lines), None)
    modulations = lines["modulation"].to_numpy() if "modulation" in lines else carriers
    sources = lines["source"].to_numpy() if "source" in lines else np.full(len(lines), None)
    tol = line_tolerance(lines, resolution_hz=resolution_hz, speed_tolerance=speed_tolerance,
                         resolution_tolerance_bins=resolution_tolerance_bins,
                         locked_tolerance=locked_tolerance)
    prior = np.array([_prior(k, h) for k, h in zip(kinds, harm)])
    alias = aliases(lf, prior)
    pco = coincidence_probability(lf, tol, kinds, counted=~alias)
    # slip-aware bearing families: the lines of a family move together by one fitted factor
    # and are then matched within a tight tolerance (the chance p keeps the wide window)
    lf, tol = _fit_slips(fpk, lines, lf, tol, resolution_hz, resolution_tolerance_bins,
                         speed_tolerance, weight=snr)
    rules = SupportRules(names, kinds, harm, carriers, modulations)
    band = (0.0, float(lf.max()) if lf.size else 1.0) if band_hz is None else band_hz
    _, evident = family_evidence(fpk, lf, tol, family_keys(lines), band_hz=band, exclude=alias)
    err = fpk[:, None] - lf[None, :]
    fits = np.abs(err) <= tol[None, :]
    fits[:, alias] = False
    close = np.where(fits, np.exp(-2.0 * (err / tol[None, :]) ** 2), 0.0)
    strength = np.maximum(0.0, 1.0 - 0.5 * min_snr / snr) if len(snr) else np.zeros(0)
    base = close * (prior * (1.0 - pco))[None, :]
    present_from = 0.5 * reporting_threshold
    # start from "nothing supported" and grow the support until the assignment settles
    gate = rules.factor(np.zeros(len(lf), dtype=bool), evident)
    for _ in range(6):
        score = base * gate[None, :]
        choice = _assign(score)
        conf = np.zeros(len(fpk))
        ok = choice >= 0
        ci, cj = np.flatnonzero(ok), choice[ok]
        total = score.sum(axis=1)
        conf[ci] = (close[ci, cj] * strength[ci] * (1.0 - pco[cj]) * gate[cj]
                    * score[ci, cj] / total[ci])
        present = np.zeros(len(lf), dtype=bool)
        present[cj[conf[ci] >= present_from]] = True
        new_gate = rules.factor(present, evident)
        if np.array_equal(new_gate, gate):
            break
        gate = new_gate
    rows = []
    for i in range(len(fpk)):
        j = choice[i]
        base_row = {"frequency_hz": fpk[i], "amplitude": float(peaks.amplitude[i]), "snr": snr[i],
                    "damping_ratio": float(peaks.damping_ratio[i]), "tone_like": bool(peaks.tone_like[i])}
        if j < 0:
            rows.append({**base_row, "match": None, "kind": None, "harmonic": None,
                         "line_frequency_hz": np.nan, "error_hz": np.nan, "tolerance_hz": np.nan,
                         "confidence": 0.0, "family": None, "p_coincidence": np.nan,
                         "family_support": 0})
            continue
        rows.append({**base_row, "match": names[j], "kind": kinds[j], "harmonic": int(harm[j]),
                     "line_frequency_hz": lf[j], "error_hz": fpk[i] - lf[j], "tolerance_hz": tol[j],
                     "confidence": conf[i], "family": _family(names[j], kinds[j], carriers[j], sources[j]),
                     "p_coincidence": pco[j], "family_support": 0, "_gate": gate[j]})
    df = pd.DataFrame(rows)
    if len(df):
        if "_gate" not in df:
            df["_gate"] = np.nan
        k, p_eff = family_support(df, present_from=present_from, resolution_hz=resolution_hz,
                                  locked_tolerance=REFINED_SPEED_TOLERANCE)
        pre = df["confidence"].to_numpy(float)
        pj = df["p_coincidence"].to_numpy(float)
        conf = np.divide(pre, 1.0 - pj, out=np.zeros_like(pre), where=pj < 1.0) * (1.0 - p_eff)
        close_j = np.exp(-2.0 * (df["error_hz"].to_numpy(float) / df["tolerance_hz"].to_numpy(float)) ** 2)
        df["family_support"] = k
        df["p_coincidence"] = np.where(df["match"].notna(), p_eff, np.nan)
        df["confidence"] = 1.0 - (1.0 - conf) * 0.5 ** (k * np.nan_to_num(close_j))
        df["explained"] = df["confidence"] >= reporting_threshold
    else:
        df = pd.DataFrame(columns=PEAK_COLUMNS)
        df["explained"] = df["explained"].astype(bool)
    return df[PEAK_COLUMNS]


def _assign(score: np.ndarray) -> np.ndarray:
    """Greedy one-to-one assignment of peaks (rows) to lines (columns) by descending score."""
    choice = np.full(score.shape[0], -1)
    if not score.size:
        return choice
    taken = np.zeros(score.shape[1], dtype=bool)
    flat = np.argsort(-score, axis=None, kind="stable")
    n_pos = int(np.count_nonzero(score > 0))
    for i, j in zip(*np.unravel_index(flat[:n_pos], score.shape)):
        if choice[i] < 0 and not taken[j]:
            choice[i] = j
            taken[j] = True
    return choice


def _families(df: pd.DataFrame, lines: pd.DataFrame):
    ex = df[df["explained"]]
    harm_rows = []
    for fam, g in ex[ex["kind"] != "sideband"].groupby("family"):
        if len(g) >= 2:
            g = g.sort_values("harmonic")
            harm_rows.append({"family": fam, "kind": g["kind"].iloc[0], "harmonics": g["harmonic"].tolist(),
                              "frequency_hz": g["frequency_hz"].round(6).tolist(),
                              "amplitude": g["amplitude"].tolist()})
    side_rows = []
    sb = ex[ex["kind"] == "sideband"]
    if len(sb):
        info = lines.drop_duplicates("name").set_index("name")
        sb = sb.assign(carrier=sb["match"].map(info["carrier"]), modulation=sb["match"].map(info["modulation"]),
                       order=sb["match"].map(info["order"]))
        for (car, mod), g in sb.groupby(["carrier", "modulation"]):
            carrier_found = bool((ex["match"] == car).any())
            if carrier_found or len(g) >= 2:
                side_rows.append({"carrier": car, "modulation": mod, "carrier_found": carrier_found,
                                  "orders": sorted(int(o) for o in g["order"]),
                                  "frequency_hz": g.sort_values("order")["frequency_hz"].round(6).tolist()})
    return (pd.DataFrame(harm_rows, columns=["family", "kind", "harmonics", "frequency_hz", "amplitude"]),
            pd.DataFrame(side_rows, columns=["carrier", "modulation", "carrier_found", "orders", "frequency_hz"]))


def refine_speed(peaks, lines: pd.DataFrame, *, resolution_hz: float, speed_tolerance: float,
                 bound: tuple[float, float] | None = None):
    """Relative speed correction that best aligns the peaks with the speed-locked lines.

    Every (peak, line) pair within ``speed_tolerance`` (lines: shaft and rotor 1-3X, mesh
    1-3X; never the dense comb of high shaft harmonics) proposes a factor
    ``f_peak / f_line``; the factor supported by the most peaks (Gaussian weights of width
    one resolution bin, weighted by log SNR) wins. ``bound = (lo, hi)`` keeps only factors
    in that range (a speed channel's ``mean +- 3 sd``). Returns ``(factor, support)``;
    factor 1.0 and support 0 when fewer than two peaks agree.
    """
    factor, support, _ = _refine(peaks, lines, resolution_hz, speed_tolerance, bound)
    return factor, support


def _refine(peaks, lines, resolution_hz, speed_tolerance, bound=None):
    """:func:`refine_speed` plus the standard error of the factor (relative, from the scatter
    of the agreeing pairs, at least one resolution bin over the highest line used / the
    number of pairs)."""
    use = lines[lines["kind"].isin(("shaft", "rotor", "mesh")) & (lines["harmonic"] <= 3)]
    fl = use["frequency_hz"].to_numpy(float)
    fp = np.asarray(peaks.frequency_hz, float)
    if len(fl) == 0 or len(fp) < 2:
        return 1.0, 0, np.inf
    w = np.log(np.maximum(np.asarray(peaks.snr, float), 1.0 + 1e-9))
    ratio = fp[:, None] / fl[None, :]
    ok = np.abs(ratio - 1.0) <= speed_tolerance
    if bound is not None:
        ok &= (ratio >= bound[0]) & (ratio <= bound[1])
    ip, il = np.nonzero(ok)
    if len(ip) < 2:
        return 1.0, 0, np.inf
    cand = ratio[ip, il]
    sig = resolution_hz / fl[il]                       # width in factor units per pair
    d = (cand[:, None] - cand[None, :]) / sig[None, :]
    g = np.exp(-0.5 * d ** 2) * w[ip][None, :]
    # one vote per peak: the best-fitting line of each peak
    votes = np.zeros((len(cand), len(fp)))
    np.maximum.at(votes.T, ip, g.T)
    score = votes.sum(axis=1)
    best = int(np.argmax(score))
    support = int(np.count_nonzero(votes[best] > np.exp(-0.5) * w.min()))
    if support < 2:
        return 1.0, 0, np.inf
    near = np.abs(d[best]) <= 1.0
    wt = w[ip][near] / sig[near] ** 2
    factor = float(np.average(cand[near], weights=wt))
    n = int(np.count_nonzero(near))
    scatter = float(np.sqrt(np.average((cand[near] - factor) ** 2, weights=wt)))
    se = max(scatter, float(np.min(sig[near]))) / np.sqrt(max(n - 1, 1))
    return factor, support, se


def _pick_channel(record, channel):
    if channel is not None:
        return record.channel(channel)
    chans = [record.channel(n) for n in record.names]
    if len(chans) == 1:
        return chans[0]
    for q in ("acceleration", "angular_acceleration", "internal_torque", "torque", "velocity"):
        for c in chans:
            if c.quantity == q:
                return c
    raise field_error("channel", f"must be given for a record with several channels "
                      f"({', '.join(record.names)})", None)


def identify(record, drivetrain, *, channel: str | None = None, speed_rpm: float | None = None,
             method: str = "fft", speed_tolerance: float = 0.02, min_snr: float = DEFAULT_MIN_SNR,
             max_peaks: int = 100, band_hz: tuple[float, float] | None = None,
             reporting_threshold: float = REPORTING_THRESHOLD, window: str = "hann",
             level: int | None = None, wavelet: str = "sym8", envelope_band_hz="kurtogram",
             max_envelope_hz: float | None = None, shaft_harmonics: int | None = None,
             resolution_tolerance_bins: float = 1.0, refine: bool = True,
             combinations: bool = True, order_when_speed_varies: bool = True,
             load_modulation: bool = True, prewhiten: bool = False,
             bearing_envelope: bool = False) -> Identification:
    """Identify the frequencies in one channel of a record.

    Parameters
    ----------
    record : cmtools.records.Record or path
        The record (a path is read with :func:`cmtools.records.read_record`).
    drivetrain : Drivetrain, str or path
        The machine (preset name or TOML file, see :func:`cmtools.drivetrain.load_drivetrain`).
    channel : str, optional
        Channel name; default the only channel, else the first acceleration channel.
    speed_rpm : float, optional
        Speed of the drivetrain's reference shaft, rpm; default ``record.metadata["speed_rpm"]``.
    method : {"fft", "wavelet", "envelope", "order"}
        Spectrum searched: plain amplitude spectrum; wavelet-packet node spectra (``level``,
        ``wavelet``); envelope spectrum (band ``envelope_band_hz`` or by kurtogram, up to
        ``max_envelope_hz``, default 3.5 x the highest bearing line); order spectrum (speed
        from a ``speed`` or ``pulse`` channel of the record, else tracked on the strongest
        shaft or mesh line), converted to Hz at the mean speed.
    speed_tolerance : float
        Relative speed uncertainty of the match (default 0.02).
    min_snr : float
        Peak detection threshold over the local floor (linear).
    max_peaks : int
        Strongest peaks kept.
    band_hz : (float, float), optional
        Search band, Hz.
    reporting_threshold : float
        Confidence from which a match counts as an explanation.
    window : str
        Window for the fft and wavelet spectra.
    shaft_harmonics : int, optional
        Shaft harmonics in the line table; default enough to cover the searched band
        (at most 50). Mesh harmonics: enough for the lowest first-harmonic mesh to cover the
        band (3 to 10). High harmonics get lower priors (see ``_prior``).
    refine : bool
        Refine the speed from the peaks (:func:`refine_speed`); when at least two peaks
        agree, the lines are recomputed at the refined speed and speed-locked lines are
        matched within :data:`REFINED_SPEED_TOLERANCE` (bearing lines keep
        ``speed_tolerance`` for rolling slip). ``details["speed_rpm_estimated"]`` holds it.
    envelope_band_hz : (float, float) or "kurtogram"
        Demodulation band of the envelope path, Hz (default: the kurtogram's).
    prewhiten : bool
        Envelope path: cepstral pre-whitening before the kurtogram and the demodulation.
    bearing_envelope : bool
        Also run the bearing path (``method="envelope"`` at this result's speed, the same
        channel, band and thresholds) and return its :class:`BearingEnvelope` as
        ``envelope``, when the drivetrain has bearings or ``envelope_band_hz`` is given
        (for ``method="envelope"`` it is always returned).

    Returns
    -------
    Identification
    """
    from cmtools.drivetrain import load_drivetrain
    from cmtools.kinematics import frequency_table

    if not hasattr(record, "channel"):
        from cmtools.records import read_record

        record = read_record(record)
    dt = drivetrain if hasattr(drivetrain, "stages") else load_drivetrain(drivetrain)
    if method not in METHODS:
        raise field_error("method", f"must be one of {', '.join(METHODS)}", method)
    speed_tolerance = as_positive(speed_tolerance, "speed_tolerance")
    ch = _pick_channel(record, channel)
    ev = speed_evidence(record, dt)
    details: dict = {}
    warns: list[dict] = []
    if speed_rpm is not None:
        details["speed_source"] = "argument"
    else:
        speed_rpm = record.metadata.get("speed_rpm") if record.metadata else None
        if speed_rpm is not None:
            details["speed_source"] = "record metadata speed_rpm"
        elif ev is not None:
            speed_rpm = ev.mean_rpm
            details["speed_source"] = f"mean of channel {ev.channel}"
        else:
            raise field_error("speed_rpm", "must be given (the record has no speed_rpm metadata "
                              "and no speed channel)", None)
    speed_rpm = as_positive(speed_rpm, "speed_rpm")
    if ev is not None:
        details.update(speed_channel=ev.channel, speed_channel_mean_rpm=ev.mean_rpm,
                       speed_channel_sd_rpm=ev.sd_rpm)
    fs = float(record.fs_hz)
    x = as_signal(ch.data, f"channel {ch.name!r}")
    duration = x.size / fs
    base_lines = frequency_table(dt, speed_rpm, bearing_harmonics=3)
    slow = slowest_shaft_hz(base_lines)
    if slow is not None and slow * duration < MIN_REVOLUTIONS:
        warns.append(warning("short_record", f"the record ({duration:.3g} s) spans "
                             f"{slow * duration:.3g} revolutions of its slowest shaft ({slow:.4g} Hz), "
                             f"fewer than {MIN_REVOLUTIONS:g}: slow-shaft lines and sidebands are "
                             "not resolved"))
    mesh1 = base_lines[(base_lines["kind"] == "mesh") & (base_lines["harmonic"] == 1)
                       & base_lines["name"].str.endswith(".mesh.1x")]["frequency_hz"]
    if method == "fft" and ev is not None and order_when_speed_varies:
        top = mesh1[mesh1 < (fs / 2 if band_hz is None else band_hz[1])]
        f_top = float(top.max()) if len(top) else (slow or 0.0)
        smear = ev.spread_rel * f_top
        if smear > fs / x.size:
            method = "order"
            warns.append(warning("speed_varies", f"the speed of {ev.channel} varies by "
                                 f"{100 * ev.spread_rel:.3g} % (10-90 %), {smear:.3g} Hz at "
                                 f"{f_top:.4g} Hz, more than the {fs / x.size:.3g} Hz resolution: "
                                 "analysed in the order domain"))
    if method == "fft":
        spec = amplitude_spectrum(x, fs, window=window, unit=ch.unit, quantity=ch.quantity)
    elif method == "wavelet":
        ns = node_spectra(x, fs, level=level, wavelet=wavelet, window=window, unit=ch.unit,
                          quantity=ch.quantity)
        spec = ns.as_spectrum()
        details["wavelet_level"] = ns.level
    elif method == "envelope":
        bl = base_lines[base_lines["kind"] == "bearing"]
        if max_envelope_hz is None:
            max_envelope_hz = min(fs / 4, 3.5 * float(bl["frequency_hz"].max()) if len(bl) else 1000.0)
        k_opts = {"max_samples": KURTOGRAM_MAX_SAMPLES}
        if isinstance(envelope_band_hz, str) and len(bl):
            k_opts["min_band_width_hz"] = min(_defect_band_hz(base_lines), fs / 8)
        es = envelope_spectrum(x, fs, band_hz=envelope_band_hz, fmax_hz=max_envelope_hz,
                               unit=ch.unit, quantity=ch.quantity, kurtogram_options=k_opts,
                               prewhiten=prewhiten, squared=SQUARED_ENVELOPE)
        spec = es.spectrum
        details.update(envelope_band_hz=list(es.band_hz), band_kurtosis=es.band_kurtosis,
                       envelope_kind="squared" if SQUARED_ENVELOPE else "plain",
                       prewhitened=bool(prewhiten),
                       envelope_min_band_hz=k_opts.get("min_band_width_hz"))
    else:
        spec, speed_rpm = _order_method(record, x, fs, dt, base_lines, speed_rpm, speed_tolerance,
                                        details, warns)
        base_lines = frequency_table(dt, speed_rpm, bearing_harmonics=3)
    details["method_used"] = method
    f_hi = float(spec.frequency_hz[-1]) if band_hz is None else float(band_hz[1])
    if shaft_harmonics is None:
        sh = base_lines[(base_lines["kind"].isin(["shaft", "rotor"])) & (base_lines["harmonic"] == 1)]
        f1 = float(sh["frequency_hz"].min()) if len(sh) else f_hi
        shaft_harmonics = int(np.clip(np.ceil(f_hi / max(f1, 1e-9)), 3, 50))
    mesh_harmonics = (int(np.clip(np.ceil(f_hi / float(mesh1.min())), 3, MAX_MESH_HARMONICS))
                      if len(mesh1) else 3)
    table_options = dict(shaft_harmonics=shaft_harmonics, mesh_harmonics=mesh_harmonics, bearing_harmonics=3)
    lines = _line_table(dt, speed_rpm, table_options, f_hi)
    if method == "envelope":
        lines = _envelope_lines(lines)
    search = band_hz if band_hz is not None else (max(spec.resolution_hz * 3, spec.frequency_hz[1]), f_hi)
    if method == "wavelet":   # folded images are named, and do not take the lines' places
        pk = find_peaks(spec, min_snr=min_snr, max_peaks=4 * max_peaks, band_hz=search)
        ref = amplitude_spectrum(x, fs, window=window, unit=ch.unit, quantity=ch.quantity)
        images = _packet_images(pk, ref, fs, details["wavelet_level"])
        img = np.array([f in images for f in pk.frequency_hz], dtype=bool)
        keep = ((~img) & (np.cumsum(~img) <= max_peaks)) | (img & (np.cumsum(img) <= max_peaks))
        pk = _subset_peaks(pk, keep)
    else:
        pk = find_peaks(spec, min_snr=min_snr, max_peaks=max_peaks, band_hz=search)
    locked, alt = None, None
    if refine and method != "envelope":   # envelope peaks never move the speed
        details["nominal_speed_rpm"] = speed_rpm
        bound = None
        if ev is not None:
            b = ev.bound_rel
            bound = (ev.mean_rpm * (1 - b) / speed_rpm, ev.mean_rpm * (1 + b) / speed_rpm)
        free = _refine(pk, lines, spec.resolution_hz, speed_tolerance)
        factor, support, se = free if bound is None else _refine(pk, lines, spec.resolution_hz,
                                                                 speed_tolerance, bound)
        details["speed_support"] = support
        if bound is not None and free[1] >= 2 and not bound[0] <= free[0] <= bound[1]:
            alt = (speed_rpm * free[0], free[1], free[2])   # compared after matching
        if support >= 2:
            speed_rpm = speed_rpm * factor
            lines = _line_table(dt, speed_rpm, table_options, f_hi)
            locked = float(np.clip(3.0 * se, MIN_LOCKED_TOLERANCE, REFINED_SPEED_TOLERANCE))
        elif ev is not None:
            locked = float(np.clip(ev.bound_rel, MIN_LOCKED_TOLERANCE, REFINED_SPEED_TOLERANCE))
        details["speed_rpm_estimated"] = speed_rpm
        details["locked_tolerance"] = locked
    elif ev is not None and method != "envelope":
        locked = float(np.clip(ev.bound_rel, MIN_LOCKED_TOLERANCE, REFINED_SPEED_TOLERANCE))
    if combinations and method != "envelope":
        lines = pd.concat([lines, combination_lines(lines, f_hi)], ignore_index=True)
    table = match_peaks(pk, lines, resolution_hz=spec.resolution_hz, speed_tolerance=speed_tolerance,
                        resolution_tolerance_bins=resolution_tolerance_bins, min_snr=min_snr,
                        reporting_threshold=reporting_threshold, locked_tolerance=locked,
                        band_hz=search)
    tol_lines = line_tolerance(lines, resolution_hz=spec.resolution_hz, speed_tolerance=speed_tolerance,
                               resolution_tolerance_bins=resolution_tolerance_bins,
                               locked_tolerance=locked)
    prior = np.array([_prior(k, h) for k, h in zip(lines["kind"], lines["harmonic"])])
    fams, _ = family_evidence(pk.frequency_hz, lines["frequency_hz"].to_numpy(float), tol_lines,
                              family_keys(lines), band_hz=search,
                              exclude=aliases(lines["frequency_hz"].to_numpy(float), prior))
    if method == "wavelet" and len(table):
        details["packet_images_named"] = _name_packet_images(table, images, ref, reporting_threshold)
    if load_modulation and method == "fft" and len(table):
        mod = ModulationSpectrum.from_record(record, window=window)
        if mod is not None:
            details["load_channel"] = mod.channel
            details["load_skirt_peaks"] = explain_skirts(table, x, spec, mod, window=window,
                                                         min_snr=min_snr,
                                                         reporting_threshold=reporting_threshold)
    if alt is not None:
        n_here = int(table["explained"].sum())
        n_alt = _explained_at(pk, dt, alt[0], table_options, f_hi, combinations, spec.resolution_hz,
                              speed_tolerance, resolution_tolerance_bins, min_snr,
                              reporting_threshold, alt[2], search)
        details["best_free_speed_rpm"] = alt[0]
        if n_alt >= MISMATCH_RATIO * n_here + 2:
            warns.append(warning("drivetrain_mismatch", f"the declared lines explain {n_alt} peaks at "
                                 f"{alt[0]:.6g} rpm but {n_here} at {ev.channel}'s "
                                 f"{ev.mean_rpm:.6g} +- {3 * ev.sd_rpm:.3g} rpm: the declared teeth "
                                 "do not fit the record; the channel's speed is used"))
    if method != "envelope":
        msg = _stage_check(table, lines)
        if msg and not any(w["code"] == "drivetrain_mismatch" for w in warns):
            warns.append(warning("drivetrain_mismatch", msg))
    if method == "envelope" and len(table):
        _bearing_chance(table, lines, pk, search, spec.resolution_hz, resolution_tolerance_bins,
                        reporting_threshold, details)
    hf, sf = _families(table, lines)
    bearings = bearing_families(table, lines)
    envelope = None
    if method == "envelope":
        envelope = BearingEnvelope.from_identification(
            table, lines, bearings, es, channel=ch.name, speed_rpm=speed_rpm,
            reporting_threshold=reporting_threshold, min_band_hz=k_opts.get("min_band_width_hz"),
            band_source="kurtogram" if isinstance(envelope_band_hz, str) else "given",
            nominal=base_lines)
    elif bearing_envelope:
        envelope = bearing_path(record, dt, channel=ch.name, speed_rpm=speed_rpm,
                                envelope_band_hz=envelope_band_hz, prewhiten=prewhiten,
                                max_envelope_hz=max_envelope_hz, speed_tolerance=speed_tolerance,
                                min_snr=min_snr, max_peaks=max_peaks,
                                reporting_threshold=reporting_threshold)
    nat = natural_frequency_candidates(x, fs, lines, table, speed_tolerance=speed_tolerance,
                                       band_hz=search if method in ("fft", "wavelet") else None)
    combos = combination_products(table, lines, resolution_hz=spec.resolution_hz)
    return Identification(table, spec, lines, speed_rpm, method, ch.name, reporting_threshold, hf, sf,
                          details, nat, combos, warnings=warns, family_evidence=fams,
                          bearing_families=bearings, envelope=envelope)


def _bearing_chance(table, lines, pk, band, resolution_hz, bins, threshold, details):
    """Weigh each bearing defect family by its chance probability (in place): its rows'
    confidence times ``1 - p``, explained only when ``p <= BEARING_CHANCE_MAX``
    (:func:`cmtools.analysis._bearing.family_chance`); ``details["bearing_chance"]`` lists
    every family's ``p``. On the demo's healthy gearbox record the matcher's families were
    differences of mesh harmonics in the demodulated band (75.01 Hz = stage-3 mesh - 3x
    stage-2 mesh named hss.bpfo, its 2x and 3x beside them), weak peaks among a hundred."""
    chance = family_chance(table, lines, pk.snr, band, resolution_hz, bins)
    details["bearing_chance"] = {k: float(v) for k, v in chance.items()}
    for fam, p in chance.items():
        rows = table["family"].astype(str) == fam
        conf = table.loc[rows, "confidence"].to_numpy(float) * (1.0 - p)
        table.loc[rows, "confidence"] = conf
        table.loc[rows, "p_coincidence"] = np.fmax(
            table.loc[rows, "p_coincidence"].to_numpy(float), p)
        table.loc[rows, "explained"] = (conf >= threshold) & (p <= BEARING_CHANCE_MAX)


def _explained_at(pk, dt, speed_rpm, table_options, f_hi, combinations, resolution_hz,
                  speed_tolerance, resolution_tolerance_bins, min_snr, reporting_threshold, se,
                  search) -> int:
    """Peaks explained when the lines are put at another speed (the drivetrain check)."""
    lines = _line_table(dt, speed_rpm, table_options, f_hi)
    if combinations:
        lines = pd.concat([lines, combination_lines(lines, f_hi)], ignore_index=True)
    locked = float(np.clip(3.0 * se, MIN_LOCKED_TOLERANCE, REFINED_SPEED_TOLERANCE))
    t = match_peaks(pk, lines, resolution_hz=resolution_hz, speed_tolerance=speed_tolerance,
                    resolution_tolerance_bins=resolution_tolerance_bins, min_snr=min_snr,
                    reporting_threshold=reporting_threshold, locked_tolerance=locked, band_hz=search)
    return int(t["explained"].sum())


def _line_table(dt, speed_rpm, options, f_hi):
    """Kinematic lines up to ``f_hi`` (Hz); sidebands only around mesh harmonics 1-3 (those of
    high harmonics would crowd the table with near-coincident candidates)."""
    from cmtools.kinematics import frequency_table

    t = frequency_table(dt, speed_rpm, **options)
    t = t[(t["frequency_hz"] > 0) & (t["frequency_hz"] <= f_hi * 1.05)]
    side = t["kind"] == "sideband"
    carrier_h = t["carrier"].astype(str).str.extract(r"\.(\d+)x$")[0].astype(float)
    t = t[~side | ~(carrier_h > 3)]
    return t.reset_index(drop=True)
