"""One level of the periodized DWT (private), a faster equivalent of
``pywt.dwt(x, wavelet, mode="periodization")`` for even lengths.

``a[i] = sum_j lo[j] x[(2 i + F/2 - j) mod n]`` and the same with ``hi`` (``F`` the filter
length): PyWavelets' periodization convention, verified against it to rounding. Interior
outputs are computed in blocks from de-interleaved (even/odd) copies so that the inner loop
over outputs is contiguous and vectorises; the few wrapped outputs at the ends use the
modulo form. Falls back to PyWavelets without numba.
"""

from __future__ import annotations

import numpy as np
import pywt

from ._wpfilters import njit

__all__ = ["dwt_periodized"]


@njit(cache=True, fastmath=True)
def _dwt_per(x, lo, hi, out_lo, out_hi):  # pragma: no cover - compiled
    n = x.shape[0]
    half = n // 2
    nf = lo.shape[0]
    off = nf // 2
    i0 = (nf - off) // 2                 # first output without wrap-around
    i1 = min(half, (n - off + 1) // 2)   # one past the last output without wrap-around
    for i in range(half):
        if i0 <= i < i1:
            continue
        sa = 0.0
        sd = 0.0
        for j in range(nf):
            v = x[(2 * i + off - j) % n]
            sa += lo[j] * v
            sd += hi[j] * v
        out_lo[i] = sa
        out_hi[i] = sd
    block = 4096
    f2 = (nf + 1) // 2 + 1
    xe = np.empty(block + f2, dtype=x.dtype)
    xo = np.empty(block + f2, dtype=x.dtype)
    for c0 in range(i0, i1, block):
        c1 = min(i1, c0 + block)
        m = c1 - c0
        b = 2 * c0 + off - (nf - 1)
        for k in range(m + f2 - 1):
            p = b + 2 * k
            xe[k] = x[p] if p < n else 0.0
            xo[k] = x[p + 1] if p + 1 < n else 0.0
        for i in range(m):
            out_lo[c0 + i] = 0.0
            out_hi[c0 + i] = 0.0
        for j in range(nf):
            q = nf - 1 - j
            s = q // 2
            hl = lo[j]
            hh = hi[j]
            src = xe if q % 2 == 0 else xo
            for i in range(m):
                v = src[i + s]
                out_lo[c0 + i] += hl * v
                out_hi[c0 + i] += hh * v


def dwt_periodized(x: np.ndarray, wavelet: pywt.Wavelet, out_lo=None, out_hi=None):
    """Approximation and detail coefficients of one periodized DWT level of ``x``
    (even length, contiguous), written into ``out_lo``/``out_hi`` when given."""
    n = len(x)
    if n % 2 or not x.flags.c_contiguous:
        a, d = pywt.dwt(x, wavelet, mode="periodization")
        if out_lo is not None:
            out_lo[:], out_hi[:] = a, d
            return out_lo, out_hi
        return a, d
    out_lo = np.empty(n // 2, dtype=x.dtype) if out_lo is None else out_lo
    out_hi = np.empty(n // 2, dtype=x.dtype) if out_hi is None else out_hi
    lo = np.asarray(wavelet.dec_lo, dtype=x.dtype)
    hi = np.asarray(wavelet.dec_hi, dtype=x.dtype)
    try:
        _dwt_per(x, lo, hi, out_lo, out_hi)
    except Exception:  # noqa: BLE001 - numba unavailable or failed: PyWavelets
        a, d = pywt.dwt(x, wavelet, mode="periodization")
        out_lo[:], out_hi[:] = a, d
    return out_lo, out_hi
