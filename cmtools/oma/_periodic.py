"""Removal of the parts of a record that repeat with a known period (private).

A drivetrain at constant speed repeats each gear's tooth deviations once per revolution of
that gear relative to its mesh partner, and each mesh harmonic is a harmonic of a shaft's
rotation; the response to them is periodic with those periods. Subtracting the synchronous
average of each period (phase-binned at four bins per sample period, linear interpolation
back onto the samples) removes every harmonic of that period and nothing else but the
broadband response's own average at those exact harmonics (a ``1/M`` share of it after
``M`` periods). Non-synchronous content leaks into an average as ``~1/sqrt(M)`` of itself.
"""

from __future__ import annotations

import numpy as np

__all__ = ["remove_periodic", "drivetrain_periods"]


def remove_periodic(y: np.ndarray, fs_hz: float, periods_s, *, min_periods: int = 8):
    """``y`` (channels x samples) with the synchronous average of every period subtracted.

    Periods covered fewer than ``min_periods`` times by the record are skipped. Returns the
    cleaned copy and the periods used.
    """
    y = np.array(y, dtype=float, copy=True)
    n = y.shape[1]
    t = np.arange(n) / fs_hz
    used = []
    for P in periods_s:
        if not np.isfinite(P) or P <= 0 or n / fs_hz < min_periods * P:
            continue
        nb = max(8, int(np.ceil(4 * P * fs_hz)))
        ph = np.mod(t / P, 1.0) * nb
        k = np.floor(ph).astype(int) % nb
        cnt = np.bincount(k, minlength=nb).astype(float)
        cnt[cnt == 0] = np.nan
        for c in range(y.shape[0]):
            avg = np.bincount(k, weights=y[c], minlength=nb) / cnt
            avg = np.where(np.isfinite(avg), avg, np.nanmean(avg))
            # bin centres at (j + 0.5): interpolate periodically
            ext = np.concatenate([avg[-1:], avg, avg[:1]])
            pos = ph - 0.5 + 1.0
            j = np.floor(pos).astype(int)
            w = pos - j
            y[c] -= (1 - w) * ext[j] + w * ext[np.minimum(j + 1, nb + 1)]
        used.append(float(P))
    return y, used


def drivetrain_periods(drivetrain, speed_rpm, shaft=None):
    """Rotation periods whose repetitions a drivetrain puts into a record, s.

    Every shaft's revolution; per planetary stage also the planets' spin and the sun's
    revolution relative to the carrier (their teeth meet the ring and sun teeth once per
    relative revolution).
    """
    from cmtools.kinematics import frequency_table

    t = frequency_table(drivetrain, speed_rpm, shaft=shaft, sidebands=0)
    freqs = list(t[(t.kind.isin(["shaft"])) & (t.harmonic == 1)].frequency_hz)
    freqs += list(t[(t.kind == "rotor") & (t.harmonic == 1)].frequency_hz)
    freqs += list(t[t.name.str.endswith("planet.spin_rel")].frequency_hz)
    fault = t[t.name.str.endswith("sun.fault")]
    stages = list(getattr(drivetrain, "stages", ()))
    for _, row in fault.iterrows():
        try:
            n_pl = int(stages[int(row["name"].split(".")[0][5:]) - 1].planets)
        except (ValueError, IndexError, AttributeError, TypeError):
            continue
        freqs.append(float(row["frequency_hz"]) / n_pl)      # sun relative to the carrier
    out = sorted({round(1.0 / f, 12) for f in freqs if f > 0})
    return out
