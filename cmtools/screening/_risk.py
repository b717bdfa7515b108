"""The risk rule: a crossing is a risk when it is near the operating range AND the mode couples.

Verdicts
--------
``risk``
    The crossing speed lies inside the operating range widened by the margin and the
    coupling metric reaches its threshold.
``low``
    Inside the widened range, but the mode hardly involves what the excitation acts on
    (metric below the threshold).
``unassessed``
    Inside the widened range, but the coupling cannot be judged: natural frequencies without
    mode shapes, or no component/element of the modal data matches the excitation. Not safe.
``clear``
    Outside the widened range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cmtools.screening._coupling import match_names

__all__ = ["Risk", "assess_crossing", "VERDICTS"]

VERDICTS = ("risk", "unassessed", "low", "clear")


@dataclass(frozen=True)
class Risk:
    """The screening verdict of one crossing, explained in numbers.

    Attributes
    ----------
    excitation, alias, kind : str
        The excitation line (see :class:`Excitation`).
    mode : int
        Mode number.
    mode_label : str
    natural_frequency_hz : float
        Units: Hz.
    crossing_speed_rpm : float
        Units: rpm of the reference shaft.
    in_margin_range : bool
    metric : str
        ``strain_energy_share`` or ``kinetic_energy_share``.
    targets : tuple of str
        The elements or components of the modal data the metric sums over.
    value : float
        The metric (fraction 0-1); NaN when unassessed.
    threshold : float
        Fraction at or above which a coupled crossing is a risk.
    verdict : str
        ``risk``, ``low``, ``unassessed`` or ``clear``.
    reason : str
        One sentence with the numbers behind the verdict.
    """

    excitation: str
    alias: str
    kind: str
    mode: int
    mode_label: str
    natural_frequency_hz: float
    crossing_speed_rpm: float
    in_margin_range: bool
    metric: str
    targets: tuple
    value: float
    threshold: float
    verdict: str
    reason: str

    @property
    def is_risk(self) -> bool:
        return self.verdict == "risk"


def _join(names) -> str:
    names = list(names)
    if len(names) <= 3:
        return "+".join(names)
    return f"{len(names)} elements ({names[0]}, {names[1]}, ... {names[-1]})"


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def assess_crossing(crossing, excitation, modes, mode_pos: int, target, *,
                    margin_range_rpm, margin_text: str, strain_threshold: float,
                    kinetic_threshold: float) -> Risk:
    """Judge one crossing (see the module docstring for the rule).

    ``target`` is the excitation's ``(metric, patterns)`` from
    :func:`cmtools.screening._coupling.coupling_target`.
    """
    metric, patterns = target
    threshold = strain_threshold if metric == "strain_energy_share" else kinetic_threshold
    lo, hi = margin_range_rpm
    where = (f"crosses at {crossing.crossing_speed_rpm:.1f} rpm, "
             f"{'inside' if crossing.in_margin_range else 'outside'} "
             f"{lo:.1f}-{hi:.1f} rpm ({margin_text})")
    base = dict(excitation=excitation.name, alias=excitation.alias, kind=excitation.kind,
                mode=crossing.mode, mode_label=crossing.mode_label,
                natural_frequency_hz=crossing.natural_frequency_hz,
                crossing_speed_rpm=crossing.crossing_speed_rpm,
                in_margin_range=crossing.in_margin_range, metric=metric, threshold=threshold)
    what = "strain energy" if metric == "strain_energy_share" else "kinetic energy"
    table = (modes.strain_energy_share if metric == "strain_energy_share"
             else modes.kinetic_energy_share)
    targets: tuple = ()
    value = math.nan
    if table is not None:
        targets = tuple(match_names(table.columns, patterns))
        if targets:
            cols = table.columns.get_indexer(list(targets))
            value = float(np.clip(table.to_numpy()[mode_pos, cols].sum(), 0.0, 1.0))
    if not crossing.in_margin_range:
        return Risk(**base, targets=targets, value=value, verdict="clear", reason=where)
    if not modes.has_shapes:
        return Risk(**base, targets=(), value=math.nan, verdict="unassessed",
                    reason=f"{where}; natural frequencies given without mode shapes, so the "
                           f"{what} share cannot be judged (not safe)")
    if table is None:
        return Risk(**base, targets=(), value=math.nan, verdict="unassessed",
                    reason=f"{where}; the modal data has no {what} shares (not safe)")
    if not targets:
        return Risk(**base, targets=(), value=math.nan, verdict="unassessed",
                    reason=f"{where}; no {'element' if metric.startswith('strain') else 'component'}"
                           f" of the modal data matches {', '.join(patterns)} (not safe)")
    share = f"{_pct(value)} of the mode's {what} is in {_join(targets)}"
    if value >= threshold:
        return Risk(**base, targets=targets, value=value, verdict="risk",
                    reason=f"{where}; {share} >= threshold {_pct(threshold)}")
    return Risk(**base, targets=targets, value=value, verdict="low",
                reason=f"{where}; {share} < threshold {_pct(threshold)}")
