"""Input validation shared by the analysis functions (private).

Every check raises :class:`cmtools.errors.InputError` with one line naming the field.
NaN or infinite samples are never treated as data: a record with gaps must be filled or
split by the caller.
"""

from __future__ import annotations

import numpy as np

from cmtools.errors import field_error

__all__ = ["as_signal", "as_fs", "as_positive", "as_band"]


def as_signal(x, field: str = "x", *, min_samples: int = 2, allow_constant: bool = False) -> np.ndarray:
    """Return ``x`` as a 1-D float array (float32 kept, everything else float64), or raise.

    Raises for: not 1-D, fewer than ``min_samples`` samples, NaN/inf samples, constant data.
    """
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise field_error(field, "must be a real numeric array", f"dtype {arr.dtype}")
    if arr.ndim != 1:
        if arr.ndim == 2 and 1 in arr.shape:
            arr = arr.ravel()
        else:
            raise field_error(field, "must be a 1-D array of samples", f"shape {arr.shape}")
    if arr.size == 0:
        raise field_error(field, "must not be empty", "0 samples")
    if arr.size < min_samples:
        raise field_error(field, f"must have at least {min_samples} samples", f"{arr.size} samples")
    if arr.dtype != np.float32:
        arr = arr.astype(np.float64, copy=False)
    # np.isfinite(sum) is a fast first test; only on failure locate the gap
    total = float(np.add.reduce(arr, dtype=np.float64))
    if not np.isfinite(total):
        bad = ~np.isfinite(arr)
        nbad = int(np.count_nonzero(bad))
        if nbad:
            first = int(np.argmax(bad))
            raise field_error(field, "must be finite (NaN/inf gaps are never treated as data; "
                              "fill or split the record)",
                              f"{nbad} non-finite samples, first at index {first}")
        raise field_error(field, "must have a finite sum (values too large)", "overflow")
    if not allow_constant:
        first_val = arr[0]
        if np.all(arr == first_val):
            raise field_error(field, "must not be constant (no signal to analyse)",
                              f"all {arr.size} samples = {float(first_val)!r}")
    return arr


def as_fs(fs, field: str = "fs") -> float:
    """Return the sample rate in Hz as a positive finite float, or raise."""
    return as_positive(fs, field)


def as_positive(value, field: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float > 0 (>= 0 with ``allow_zero``), or raise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise field_error(field, "must be a positive number", value) from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise field_error(field, "must be a positive finite number", value)
    return v


def as_band(band, fs: float, field: str = "band_hz") -> tuple[float, float]:
    """Return a frequency band ``(low, high)`` in Hz with 0 <= low < high <= fs/2, or raise."""
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise field_error(field, "must be a pair (low_hz, high_hz)", band) from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or not (0 <= lo < hi <= fs / 2 * (1 + 1e-12)):
        raise field_error(field, f"must satisfy 0 <= low < high <= fs/2 = {fs / 2:g} Hz", band)
    return lo, min(hi, fs / 2)
