"""Argument checks shared by the OMA functions (private)."""

from __future__ import annotations

import math

import numpy as np

from cmtools.errors import field_error

__all__ = ["as_data", "as_band", "as_int"]


def as_data(data, fs_hz, min_samples: int = 64):
    """``(y, fs)``: a finite float array (n_channels, n_samples) and a positive rate."""
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        raise field_error("fs_hz", "must be a positive number", fs_hz) from None
    if not math.isfinite(fs) or fs <= 0:
        raise field_error("fs_hz", "must be a positive number", fs_hz)
    y = np.asarray(data, dtype=float)
    if y.ndim == 1:
        y = y[None, :]
    if y.ndim != 2:
        raise field_error("data", "must be 2-D (n_channels, n_samples)", y.shape)
    if y.shape[1] < min_samples:
        raise field_error("data", f"must have at least {min_samples} samples per channel",
                          y.shape[1])
    if not np.all(np.isfinite(y)):
        raise field_error("data", "must be finite", "NaN or inf")
    std = y.std(axis=1)
    if np.any(std == 0):
        raise field_error("data", "must not hold a constant channel",
                          f"channel {int(np.flatnonzero(std == 0)[0])}")
    return y, fs


def as_band(band_hz, fs_hz):
    """``(low, high)`` with ``0 <= low < high <= fs/2``; default ``(0, 0.4 fs)``."""
    if band_hz is None:
        return 0.0, 0.4 * fs_hz
    try:
        lo, hi = (float(v) for v in band_hz)
    except (TypeError, ValueError):
        raise field_error("band_hz", "must be two numbers (low, high) in Hz", band_hz) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo or hi > fs_hz / 2:
        raise field_error("band_hz", f"must satisfy 0 <= low < high <= fs/2 = {fs_hz / 2:g} Hz",
                          band_hz)
    return lo, hi


def as_int(value, name: str, low: int):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise field_error(name, f"must be an integer >= {low}", value)
    return int(value)
