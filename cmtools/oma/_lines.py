"""Kinematic lines of a record and the harmonic tests (private)."""

from __future__ import annotations

import numpy as np
import scipy.signal

__all__ = ["kinematic_lines", "record_speed", "near_line", "kurtosis_on_line"]


def record_speed(record, drivetrain):
    """``(speed_rpm, shaft, source)``: the record's own speed (metadata, else a speed channel)."""
    meta = getattr(record, "metadata", {}) or {}
    if meta.get("speed_rpm") is not None:
        try:
            return float(meta["speed_rpm"]), None, "metadata speed_rpm"
        except (TypeError, ValueError):
            pass
    keys = set(getattr(drivetrain, "shaft_keys", ()) or ())
    for ch in record.channels:
        if ch.quantity == "speed" and ch.component in keys:
            return float(np.mean(np.abs(ch.data))), ch.component, f"channel {ch.name}"
    return None, None, None


def kinematic_lines(drivetrain, speed_rpm, shaft=None, *, max_hz=np.inf,
                    mesh_harmonics=5, shaft_harmonics=3, rotor_harmonics=None):
    """Lines a rotating drivetrain puts into a record: ``[(name, frequency_hz), ...]``.

    Mesh 1x..``mesh_harmonics``x, shaft 1x..``shaft_harmonics``x, rotor nP up to
    ``rotor_harmonics`` (default 4 x blades), planet lines 1x-3x, and every other line of
    :func:`cmtools.kinematics.frequency_table` (sidebands, hunting, assembly) up to ``max_hz``.
    """
    from cmtools.kinematics import frequency_table

    t = frequency_table(drivetrain, speed_rpm, shaft=shaft, mesh_harmonics=mesh_harmonics,
                        shaft_harmonics=shaft_harmonics, sidebands=1)
    t = t[t.kind.isin(["rotor", "shaft", "mesh", "planet", "sideband"])]
    out = [(str(n), float(f)) for n, f in zip(t.name, t.frequency_hz) if 0 < f <= max_hz]
    one_p = t[(t.kind == "rotor") & (t.harmonic == 1)].frequency_hz
    if len(one_p):
        blades = int(getattr(getattr(drivetrain, "rotor", None), "blades", 0) or
                     getattr(drivetrain, "blades", 3) or 3)
        nmax = rotor_harmonics or 4 * blades
        f1 = float(one_p.iloc[0])
        out += [(f"rotor.{k}p", k * f1) for k in range(1, nmax + 1) if k * f1 <= max_hz]
    for n, f in list(out):
        if n.endswith("planet_pass"):
            out += [(f"{n}.{k}x", k * f) for k in (2, 3) if k * f <= max_hz]
    seen, uniq = set(), []
    for n, f in out:
        if n not in seen:
            seen.add(n)
            uniq.append((n, f))
    return uniq


def near_line(frequency_hz, lines, rel_tol, abs_tol_hz=0.0):
    """The nearest line within ``max(rel_tol f, abs_tol)`` of ``frequency_hz``, or None."""
    if not lines:
        return None
    f = np.array([x[1] for x in lines])
    j = int(np.argmin(np.abs(f - frequency_hz)))
    if abs(f[j] - frequency_hz) <= max(rel_tol * frequency_hz, abs_tol_hz):
        return lines[j]
    return None


def kurtosis_on_line(x, fs_hz, frequency_hz, *, rel_width=0.01, min_samples=200):
    """Kurtosis (3 = Gaussian, 1.5 = sinusoid) of ``x`` band-passed at ``frequency_hz``.

    Band ``f (1 +- rel_width)``, 2nd-order Butterworth, zero phase. Returns NaN when the band
    holds fewer than ``min_samples`` independent samples (``2 width T``), where the estimate's
    standard deviation ``sqrt(24 / N)`` would blur the sinusoid/noise distinction.
    """
    width = 2 * rel_width * frequency_hz
    if width * len(x) / fs_hz < min_samples or frequency_hz * (1 + rel_width) >= fs_hz / 2:
        return np.nan
    sos = scipy.signal.butter(2, [frequency_hz * (1 - rel_width), frequency_hz * (1 + rel_width)],
                              "bandpass", fs=fs_hz, output="sos")
    y = scipy.signal.sosfiltfilt(sos, x)
    n = len(y)
    y = y[n // 20: n - n // 20]
    y = y - y.mean()
    v = np.mean(y ** 2)
    return float(np.mean(y ** 4) / v ** 2) if v > 0 else np.nan
