"""Separation-margin presets for resonance screening, each with where it comes from.

The margin widens the operating speed range: a crossing at speed ``n*`` is a candidate when
``(1 - m) * cut_in <= n* <= (1 + m) * cut_out``. This is the speed-domain reading of the
classical requirement that a natural frequency stays a fraction ``m`` away from every
excitation over the whole operating range.

The sources are quoted as commonly stated; the standards' texts are not shipped with
cmtools and were not checked word by word. Use the number your certifier asks for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cmtools.errors import field_error

__all__ = ["MarginPreset", "MARGIN_PRESETS", "resolve_margin"]


@dataclass(frozen=True)
class MarginPreset:
    """A named separation margin.

    Attributes
    ----------
    name : str
    fraction : float
        Margin as a fraction (0.05 = 5 %).
    source : str
        Where the number comes from, stated honestly.
    """

    name: str
    fraction: float
    source: str


MARGIN_PRESETS: dict[str, MarginPreset] = {
    p.name: p for p in (
        MarginPreset(
            "gl2010", 0.05,
            "GL 2010 Guideline for the Certification of Wind Turbines: rotor-frequency to "
            "natural-frequency ratio kept outside 0.95-1.05 (stated for tower/rotor "
            "excitation; applied here to drivetrain lines by analogy; quoted from secondary "
            "literature, not checked against the guideline text)"),
        MarginPreset(
            "dnv", 0.10,
            "DNV (DNV-ST-0126 / DNV-OS-J101 practice): +-10 % between the structure's natural "
            "frequencies and the 1P/3P bands (common design practice as quoted in the "
            "literature; not checked against the standard text)"),
        MarginPreset(
            "api684", 0.10,
            "API 617/611/610 torsional requirement as summarised in API 684 and by Wachel & "
            "Szenasi (1993): torsional natural frequencies at least 10 % away from every "
            "excitation frequency over the operating speed range"),
    )
}


def resolve_margin(margin) -> tuple[float, str]:
    """Return ``(fraction, source)`` for a margin given as a number or a preset name.

    Parameters
    ----------
    margin : float or str
        A fraction in [0, 1) (0.05 = 5 %) or a key of :data:`MARGIN_PRESETS`.
    """
    if isinstance(margin, str):
        key = margin.strip().lower()
        if key not in MARGIN_PRESETS:
            raise field_error("margin", "must be a fraction in [0, 1) or one of "
                              + ", ".join(MARGIN_PRESETS), margin)
        p = MARGIN_PRESETS[key]
        return p.fraction, f"{p.name}: {p.source}"
    if isinstance(margin, bool):
        raise field_error("margin", "must be a fraction in [0, 1)", margin)
    try:
        m = float(margin)
    except (TypeError, ValueError):
        raise field_error("margin", "must be a fraction in [0, 1)", margin) from None
    if not math.isfinite(m) or not 0 <= m < 1:
        raise field_error("margin", "must be a fraction in [0, 1)", margin)
    same = [p.name for p in MARGIN_PRESETS.values() if math.isclose(m, p.fraction)]
    if same:
        return m, f"user value {m:g} (as the {' / '.join(same)} preset)"
    return m, f"user value {m:g}"
