"""The first screen of a report as data (private): speed and its spread, warnings, and per
vibration channel its strongest lines and overall velocity (ISO 10816 / VDI 3834 band).

Nothing here decides what a peak is: the lines are the identification's confident peaks,
named as the identification named them.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from cmtools.report._skirt import is_skirt

__all__ = ["speed_spread", "record_warnings", "channel_overview",
           "VELOCITY_BAND_HZ", "N_LINES", "N_CHANNELS_SHOWN", "SPEED_SPREAD_WARN"]

#: overall vibration velocity band (ISO 10816-21 / VDI 3834-1 for wind-turbine gearboxes
#: and generators: 10-1000 Hz). Units: Hz.
VELOCITY_BAND_HZ = (10.0, 1000.0)
#: strongest lines shown per channel on the first screen
N_LINES = 5
#: vibration channels summarised on the first screen (the rest are linked)
N_CHANNELS_SHOWN = 8
#: relative speed spread (standard deviation / mean of the speed channel) above which the
#: report warns: the identification's speed tolerance (2 %) is then exceeded by the record
SPEED_SPREAD_WARN = 0.02

def speed_spread(record, drivetrain, speed_rpm: float) -> dict | None:
    """Spread of the speed over the record from a speed channel, referred to the reference
    shaft: ``{"channel", "mean_rpm", "std_rpm", "min_rpm", "max_rpm", "spread"}`` (spread =
    std / mean, a fraction), or None without a speed channel."""
    chans = [c for c in record.channels if c.quantity == "speed"]
    if not chans:
        return None
    ref = [c for c in chans if c.component == drivetrain.reference]
    ch = (ref or chans)[0]
    d = np.asarray(ch.data, float)
    mean = float(np.mean(d))
    if not math.isfinite(mean) or mean == 0:
        return None
    k = speed_rpm / mean if ch.component != drivetrain.reference else 1.0
    std = float(np.std(d))
    return {"channel": ch.name, "mean_rpm": k * mean, "std_rpm": abs(k) * std,
            "min_rpm": k * float(np.min(d)), "max_rpm": k * float(np.max(d)),
            "spread": abs(std / mean)}


def record_warnings(record, drivetrain, dt_label: str, speed_rpm: float, spread,
                    notes: list, identification_warnings=()) -> list[dict]:
    """The warnings an engineer must see first: ``[{"code", "message"}]``.

    Codes: identify's (``speed_varies``, ``drivetrain_mismatch``, ``speed_tracking_poor``,
    ``short_record``, with the channels that raised them) first, then the record's own:
    ``speed_varies`` from the speed channel's spread, ``drivetrain_mismatch`` from the
    record's metadata, ``channels_left_out`` (each says what
    it measured, so a code may appear once from identify and once from the record).
    """
    out = []
    for w in identification_warnings or ():
        if isinstance(w, dict) and "message" in w:
            out.append({**w, "code": str(w.get("code", "identification")),
                        "message": str(w["message"])})
        elif w:
            out.append({"code": "identification", "message": str(w)})
    own = []
    if spread is not None and spread["spread"] > SPEED_SPREAD_WARN:
        own.append({"code": "speed_varies", "message": (
            f"the speed varies by {100 * spread['spread']:.2g} % (std/mean of "
            f"{spread['channel']}; {spread['min_rpm']:.4g}-{spread['max_rpm']:.4g} rpm), more "
            f"than {100 * SPEED_SPREAD_WARN:g} %: lines smear over several bins; order "
            "tracking would sharpen them")})
    meta = record.metadata.get("drivetrain")
    if isinstance(meta, str) and meta and meta not in (dt_label, drivetrain.name):
        own.append({"code": "drivetrain_mismatch", "message": (
            f"the record says it was taken on {meta!r}, the report uses {dt_label!r}")})
    for n in notes:
        if "vibration channels could be analysed" in n:
            own.append({"code": "channels_left_out", "message": n})
        elif n.startswith("the ground truth is dense"):
            own.append({"code": "short_record", "message": n})
    out += own
    seen, uniq = set(), []
    for w in out:
        key = (w["code"], w["message"])
        if key not in seen:
            seen.add(key)
            uniq.append(w)
    return uniq


def is_translational_acceleration(channel) -> bool:
    """An acceleration channel (not angular) in a unit the velocity integration knows
    (:func:`cmtools.analysis.acceleration_factor`)."""
    from cmtools.analysis import acceleration_factor
    from cmtools.errors import InputError

    if channel.quantity != "acceleration":
        return False
    try:
        acceleration_factor(channel.unit, "m/s^2")
    except InputError:
        return False
    return True


def _velocity_rms_mm_s(channel, fs_hz: float) -> float:
    """Velocity RMS (mm/s) over :data:`VELOCITY_BAND_HZ` of a translational acceleration
    channel: :func:`cmtools.indicators.band_rms` of its samples (the indicators' number; the
    band ends at the Nyquist frequency of a record sampled below 2 kHz; NaN when that is
    below 10 Hz)."""
    from cmtools.indicators import band_rms

    lo, hi = VELOCITY_BAND_HZ
    if lo >= fs_hz / 2:
        return float("nan")
    return band_rms(channel.data, fs_hz, (lo, min(hi, fs_hz / 2)), quantity="velocity",
                    unit=channel.unit)


def _zone(component, v_mm_s: float):
    """VDI 3834 zone (``A/B``, ``C``, ``D``) of the 10-1000 Hz velocity RMS for a channel of a
    known component (:mod:`cmtools.indicators.zones`); None for an unknown component or a
    non-finite value (the velocity RMS is then shown alone)."""
    from cmtools.indicators import COMPONENTS, zone_of, zone_table

    if component not in COMPONENTS or not math.isfinite(v_mm_s):
        return None
    for row in zone_table(component):
        if row["quantity"] == "velocity" and tuple(row["band_hz"]) == VELOCITY_BAND_HZ:
            return zone_of(v_mm_s, row["bc"], row["cd"])
    return None


def channel_overview(spectra, threshold: float, n_lines: int = N_LINES,
                     components: dict | None = None, *, record=None) -> pd.DataFrame:
    """One row per analysed vibration channel (internal torque excluded; translational
    accelerations first): channel, quantity,
    unit, counts of confident peaks per category, the ``n_lines`` strongest confident
    lines (load skirts left out) and, for translational accelerations, the velocity RMS
    over :data:`VELOCITY_BAND_HZ` (mm/s) of the channel's samples in ``record`` (also when
    its spectrum is in the order domain; None without a ``record``) and its VDI 3834 zone
    when ``components`` (channel -> ``gearbox``, ``generator``, ``rotor_bearing``,
    ``nacelle_tower``) knows the channel's."""
    rows = []
    # translational accelerations first (they carry the overall velocity and its zone),
    # then the other vibration channels, each group in record order
    vib = [cs for cs in spectra if not cs.internal]
    vib = [cs for cs in vib if is_translational_acceleration(cs)] + \
        [cs for cs in vib if not is_translational_acceleration(cs)]
    for cs in vib:
        pk = cs.peaks
        strong = pk[pk["confidence"] >= threshold]
        lines = strong[~is_skirt(strong["match"])].copy()
        lines["amplitude"] = lines["amplitude"].astype(float)
        lines = lines.dropna(subset=["amplitude"]).nlargest(n_lines, "amplitude")
        top = [{"name": (r.match if r.category == "matched" and isinstance(r.match, str)
                         else "fn?" if r.category == "natural_candidate" else "?"),
                "frequency_hz": float(r.frequency_hz), "amplitude": float(r.amplitude),
                "category": r.category} for r in lines.itertuples(index=False)]
        v = z = None
        # from the channel's samples, not its spectrum: an order-domain spectrum (identify's
        # answer to a varying speed) gets the same 10-1000 Hz value
        if record is not None and is_translational_acceleration(cs):
            v = _velocity_rms_mm_s(record.channel(cs.channel), record.fs_hz)
            z = _zone((components or {}).get(cs.channel), v)
        counts = strong["category"].value_counts()
        rows.append({"channel": cs.channel, "quantity": cs.quantity, "unit": cs.unit,
                     "n_matched": int(counts.get("matched", 0)),
                     "n_natural_candidates": int(counts.get("natural_candidate", 0)),
                     "n_unexplained": int(counts.get("unexplained", 0)),
                     "velocity_rms_mm_s": v, "zone": z, "lines": top})
    return pd.DataFrame(rows, columns=["channel", "quantity", "unit", "n_matched",
                                       "n_natural_candidates", "n_unexplained",
                                       "velocity_rms_mm_s", "zone", "lines"])
