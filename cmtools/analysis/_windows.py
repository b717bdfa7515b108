"""Spectral windows (private): values, sums and the window's spectral kernel.

Cosine-sum windows are generated in chunks from their coefficients, so windowing a
15 M-sample record never holds a second full-length float64 window in memory. Windows are
periodic ("DFT-even"), the convention of spectral analysis (``scipy.signal.get_window``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.fft
import scipy.signal

from cmtools.errors import field_error

from ._wpfilters import njit

__all__ = ["WindowInfo", "window_info", "window_values", "apply_window", "window_kernel"]

#: periodic cosine-sum windows: w[n] = sum_k (-1)^k a_k cos(2 pi k n / N)
_COSINE_SUM = {
    "rect": (1.0,),
    "boxcar": (1.0,),
    "rectangular": (1.0,),
    "hann": (0.5, 0.5),
    "hanning": (0.5, 0.5),
    "hamming": (0.54, 0.46),
    "blackman": (0.42, 0.5, 0.08),
    "blackmanharris": (0.35875, 0.48829, 0.14128, 0.01168),
    # scipy.signal.windows.flattop coefficients (amplitude-accurate, ~0.01 dB scalloping)
    "flattop": (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368),
}

_CHUNK = 1 << 20


class WindowInfo:
    """Sums of a length-``n`` window: ``s1 = sum(w)``, ``s2 = sum(w**2)``."""

    def __init__(self, name: str, n: int, s1: float, s2: float, coefficients=None, values=None):
        self.name, self.n, self.s1, self.s2 = name, n, s1, s2
        self.coefficients = coefficients
        self.values = values

    @property
    def coherent_gain(self) -> float:
        """Mean of the window (amplitude of a bin-centred tone is multiplied by this)."""
        return self.s1 / self.n

    @property
    def enbw_bins(self) -> float:
        """Equivalent noise bandwidth in bins of ``fs/n`` (hann: 1.5, flattop: 3.77)."""
        return self.n * self.s2 / self.s1 ** 2


def _name(window) -> str:
    if isinstance(window, str):
        return window.lower()
    if isinstance(window, tuple) and window and isinstance(window[0], str):
        return "custom"
    raise field_error("window", "must be a window name such as 'hann' or 'flattop'", window)


def window_info(window, n: int) -> WindowInfo:
    """Return the window's sums for length ``n`` (values only for non-cosine-sum windows)."""
    name = _name(window)
    if name in _COSINE_SUM:
        a = np.asarray(_COSINE_SUM[name])
        s1 = n * a[0]
        if n == 1:
            s1 = float(a[0] + sum((-1) ** k * a[k] for k in range(1, len(a))))
            return WindowInfo(name, n, s1, s1 ** 2, coefficients=a)
        # exact sums of the periodic window (cos terms sum to zero over a full period
        # unless 2k is a multiple of n, negligible corrections for n > 2 len(a))
        s2 = n * (a[0] ** 2 + 0.5 * np.sum(a[1:] ** 2))
        if n <= 2 * len(a):
            w = _cosine_sum(a, 0, n, n, np.float64)
            s1, s2 = float(w.sum()), float(np.square(w).sum())
        return WindowInfo(name, n, float(s1), float(s2), coefficients=a)
    try:
        w = scipy.signal.get_window(window, n, fftbins=True)
    except (ValueError, TypeError) as exc:
        raise field_error("window", f"must be a scipy.signal window ({exc})", window) from None
    return WindowInfo(name, n, float(w.sum()), float(np.square(w).sum()), values=w)


def window_values(info: WindowInfo) -> np.ndarray:
    """The window as an array of ``info.n`` values (for short, per-segment windows)."""
    if info.values is not None:
        return info.values
    return scipy.signal.get_window("boxcar" if info.name in ("rect", "rectangular") else info.name, info.n)


def _cosine_sum(a, start: int, stop: int, n: int, dtype) -> np.ndarray:
    t = np.arange(start, stop, dtype=np.float64) * (2 * np.pi / n)
    w = np.full(stop - start, a[0])
    for k in range(1, len(a)):
        w += (-1) ** k * a[k] * np.cos(k * t)
    return w.astype(dtype, copy=False)


@njit(cache=True)
def _apply_cosine_sum(x, a, subtract, out):  # pragma: no cover - compiled
    n = x.shape[0]
    na = a.shape[0]
    step = 2.0 * np.pi / n
    cs, sn = np.cos(step), np.sin(step)
    c1 = 1.0
    s1 = 0.0
    for i in range(n):
        if i % 256 == 0:  # rotation recurrence for cos(step i), re-seeded (error ~1e-15)
            c1 = np.cos(step * i)
            s1 = np.sin(step * i)
        # w = sum_k (-1)^k a_k T_k(c1)  (Clenshaw on the Chebyshev series)
        b1 = 0.0
        b2 = 0.0
        for k in range(na - 1, 0, -1):
            ak = a[k] if k % 2 == 0 else -a[k]
            b0 = ak + 2.0 * c1 * b1 - b2
            b2 = b1
            b1 = b0
        w = a[0] + c1 * b1 - b2
        out[i] = (x[i] - subtract) * w
        c1, s1 = c1 * cs - s1 * sn, s1 * cs + c1 * sn


def apply_window(x: np.ndarray, info: WindowInfo, out: np.ndarray, *, subtract: float = 0.0) -> None:
    """Write ``(x - subtract) * w`` into ``out[:len(x)]`` (one pass, no window array)."""
    n = len(x)
    if info.values is None and n > 1:
        try:
            _apply_cosine_sum(x, np.asarray(info.coefficients, dtype=np.float64), float(subtract), out[:n])
            return
        except Exception:  # noqa: BLE001 - numba unavailable: numpy chunks below
            pass
    if info.values is not None:
        np.subtract(x, subtract, out=out[:n])
        out[:n] *= info.values.astype(out.dtype, copy=False)
        return
    for i in range(0, n, _CHUNK):
        j = min(n, i + _CHUNK)
        w = _cosine_sum(info.coefficients, i, j, n, out.dtype)
        np.subtract(x[i:j], subtract, out=out[i:j])
        out[i:j] *= w


@lru_cache(maxsize=32)
def window_kernel(window: str, oversample: int = 64, half_width_bins: int = 8):
    """Magnitude of the window's spectral kernel, normalised to 1 at 0.

    Returns ``(nu, k)``: offsets ``nu`` in bins of ``fs/n`` (``-half_width .. +half_width``)
    and ``|W(nu)| / W(0)``, tabulated from a 4096-point window (the shape is independent
    of ``n`` to O(1/n^2)).
    """
    m = 4096
    info = window_info(window, m)
    w = info.values if info.values is not None else _cosine_sum(info.coefficients, 0, m, m, np.float64)
    nfft = m * oversample
    spec = np.abs(scipy.fft.fft(w, nfft))
    spec /= spec[0]
    h = half_width_bins * oversample
    k = np.concatenate([spec[-h:], spec[: h + 1]])
    nu = np.arange(-h, h + 1) / oversample
    k.setflags(write=False)
    nu.setflags(write=False)
    return nu, k
