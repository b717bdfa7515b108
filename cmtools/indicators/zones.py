"""Overall-value evaluation zones for wind turbines with a gearbox (VDI 3834 / ISO 10816-21).

The boundaries are the B/C (alert) and C/D (alarm) values of band-limited RMS acceleration
(m/s^2) and velocity (mm/s) per component, as reproduced consistently by public
implementations of VDI 3834 Part 1 (2009); ISO 10816-21:2015 Annex A gives zones of the same
form for onshore turbines up to 3 MW. The standards' texts are not freely available: check
the current editions (VDI 3834-1:2015, ISO 20816-21) before relying on these for acceptance,
and override any boundary with ``boundaries=``.

Only B/C and C/D are tabulated, so a value is in zone ``A/B`` below B/C, ``C`` from B/C up to
C/D, and ``D`` from C/D upwards: **a value at a boundary belongs to the upper zone**.

The zones assume sensors on the housings (bearing housings, gearbox casing, nacelle frame)
and the standard's evaluation periods (10 min for the nacelle/tower and the rotor bearing's
low band; 1 min suffices for the gearbox and generator bands).
"""

from __future__ import annotations

import copy
import math

from cmtools.errors import field_error

__all__ = ["COMPONENTS", "ZONE_SOURCE", "ZONE_NOTE", "EVALUATION_PERIOD_S",
           "evaluation_period_s", "zone_table", "zone_of"]

ZONE_SOURCE = ("VDI 3834 Part 1 (2009) zone boundaries as reproduced by public implementations; "
               "ISO 10816-21:2015 Annex A has the same form")
ZONE_NOTE = ("zones assume housing-mounted sensors and the standard's evaluation periods "
             "(10 min nacelle/tower and rotor-bearing low band, 1 min gearbox/generator)")

#: evaluation period of a zoned RMS, s: 10 min for the low (0.1-10 Hz) bands, 1 min for the
#: others (``../shared/reference/vdi3834_zones.json``: "10 min for nacelle/tower and
#: rotor-bearing low band, 1 min is enough for gearbox/generator bands"; the gearbox's own
#: 0.1-10 Hz band is taken as a low band)
EVALUATION_PERIOD_S = {"low": 600.0, "other": 60.0}


def evaluation_period_s(band_hz) -> float:
    """Evaluation period (s) of a zoned band ``(lo, hi)`` Hz: 600 s when it starts below
    10 Hz, else 60 s (:data:`EVALUATION_PERIOD_S`)."""
    lo = float(band_hz[0])
    return EVALUATION_PERIOD_S["low"] if lo < 10.0 else EVALUATION_PERIOD_S["other"]


#: component -> list of {quantity, band_hz, bc, cd, unit}; generator = rolling-bearing generators
_ZONES = {
    "nacelle_tower": [
        {"quantity": "acceleration", "band_hz": (0.1, 10.0), "bc": 0.3, "cd": 0.5, "unit": "m/s^2"},
        {"quantity": "velocity", "band_hz": (0.1, 10.0), "bc": 60.0, "cd": 100.0, "unit": "mm/s"},
    ],
    "rotor_bearing": [
        {"quantity": "acceleration", "band_hz": (0.1, 10.0), "bc": 0.3, "cd": 0.5, "unit": "m/s^2"},
        {"quantity": "velocity", "band_hz": (10.0, 1000.0), "bc": 2.0, "cd": 3.2, "unit": "mm/s"},
    ],
    "gearbox": [
        {"quantity": "acceleration", "band_hz": (0.1, 10.0), "bc": 0.3, "cd": 0.5, "unit": "m/s^2"},
        {"quantity": "acceleration", "band_hz": (10.0, 2000.0), "bc": 7.5, "cd": 12.0, "unit": "m/s^2"},
        {"quantity": "velocity", "band_hz": (10.0, 1000.0), "bc": 3.5, "cd": 5.6, "unit": "mm/s"},
    ],
    "generator": [
        {"quantity": "acceleration", "band_hz": (10.0, 5000.0), "bc": 10.0, "cd": 16.0, "unit": "m/s^2"},
        {"quantity": "velocity", "band_hz": (10.0, 1000.0), "bc": 6.0, "cd": 10.0, "unit": "mm/s"},
    ],
}

#: the components that have zones
COMPONENTS = tuple(_ZONES)


def _key(row) -> str:
    lo, hi = row["band_hz"]
    return f"{row['quantity']}_{lo:g}-{hi:g}"


def zone_table(component: str, boundaries: dict | None = None) -> list[dict]:
    """The zone rows of one component, with overrides applied.

    Parameters
    ----------
    component : {"gearbox", "generator", "rotor_bearing", "nacelle_tower"}
    boundaries : dict, optional
        ``{"<quantity>_<lo>-<hi>": {"bc": value, "cd": value}}`` (e.g.
        ``{"velocity_10-1000": {"bc": 3.0}}``) replacing the defaults; units as the table
        (m/s^2, mm/s).

    Returns
    -------
    list of dict
        ``quantity, band_hz, bc, cd, unit, key, overridden``.
    """
    if component not in _ZONES:
        raise field_error("component", f"must be one of {', '.join(COMPONENTS)}", component)
    rows = copy.deepcopy(_ZONES[component])
    over = dict(boundaries or {})
    keys = {_key(r) for r in rows}
    for k in over:
        if k not in keys:
            raise field_error("boundaries", f"keys must be among {', '.join(sorted(keys))} for "
                              f"{component}", k)
    for r in rows:
        r["key"] = _key(r)
        r["overridden"] = False
        for b, v in over.get(r["key"], {}).items():
            if b not in ("bc", "cd"):
                raise field_error(f"boundaries[{r['key']!r}]", "must have keys 'bc' and/or 'cd'", b)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise field_error(f"boundaries[{r['key']!r}][{b!r}]", "must be a number > 0", v)
            r[b] = float(v)
            r["overridden"] = True
        if not r["bc"] < r["cd"]:
            raise field_error(f"boundaries[{r['key']!r}]", "must keep bc < cd", (r["bc"], r["cd"]))
    return rows


def zone_of(value: float, bc: float, cd: float) -> str:
    """``"A/B"`` below ``bc``, ``"C"`` for ``bc <= value < cd``, ``"D"`` from ``cd`` up (a value
    at a boundary belongs to the upper zone)."""
    if not math.isfinite(value):
        raise field_error("value", "must be finite", value)
    if value >= cd:
        return "D"
    if value >= bc:
        return "C"
    return "A/B"
