"""Memory-lean magnitude of a real FFT (private).

``rfft_abs(buf)`` returns ``|rfft(buf)|`` (length ``N/2 + 1``) for an even-length float64 or
float32 buffer, reusing the buffer's memory: the real samples are viewed as ``N/2`` complex
values ``z[m] = y[2m] + j y[2m+1]``, transformed in place by one complex FFT of half length,
and untangled into the magnitudes. The peak memory is the buffer plus the transform's
scratch and twiddles (each half the buffer), then the output (half the buffer); nothing
stays cached afterwards. ``scipy.fft.rfft`` needs about three buffers and keeps its plan's
twiddles (the size of the buffer) in its cache. The buffer is destroyed.
"""

from __future__ import annotations

import numpy as np
import scipy.fft

from ._wpfilters import njit

_CHUNK = 1 << 19


@njit(cache=True)
def _untangle(zf, n, out):  # pragma: no cover - compiled
    m = n // 2
    step = -2.0 * np.pi / n
    cr, ci = np.cos(step), np.sin(step)
    tr, ti = 1.0, 0.0
    for k in range(m + 1):
        if (k & 255) == 0:  # re-seed the twiddle recurrence (keeps rounding at 1e-16)
            tr, ti = np.cos(step * k), np.sin(step * k)
        a = zf[k] if k < m else zf[0]
        b = zf[m - k] if k > 0 else zf[0]
        ar, ai = a.real, a.imag
        br, bi = b.real, -b.imag            # conj(z[m - k])
        er, ei = 0.5 * (ar + br), 0.5 * (ai + bi)
        # odd = -0.5j (a - b)
        orr, oi = 0.5 * (ai - bi), -0.5 * (ar - br)
        xr = er + tr * orr - ti * oi
        xi = ei + tr * oi + ti * orr
        out[k] = np.sqrt(xr * xr + xi * xi)
        tr, ti = tr * cr - ti * ci, tr * ci + ti * cr


def rfft_abs(buf: np.ndarray) -> np.ndarray:
    """``|rfft(buf)|`` of an even-length contiguous real buffer (overwritten)."""
    n = len(buf)
    if n % 2 or n < 4 or not buf.flags.c_contiguous:
        return np.abs(scipy.fft.rfft(buf))
    ctype = np.complex64 if buf.dtype == np.float32 else np.complex128
    z = buf.view(ctype)
    if ctype == np.complex64:  # numpy works on complex64 through a much larger buffer
        zf = scipy.fft.fft(z, overwrite_x=True)
    else:
        try:  # numpy >= 2: in place, and no plan cache keeping ~N complex twiddles alive
            zf = np.fft.fft(z, out=z)
        except TypeError:  # pragma: no cover - older numpy
            zf = scipy.fft.fft(z, overwrite_x=True)
    m = n // 2
    out = np.empty(m + 1, dtype=buf.dtype)
    try:
        _untangle(zf, n, out)
        return out
    except Exception:  # noqa: BLE001 - numba unavailable: numpy chunks below
        pass
    for k0 in range(0, m + 1, _CHUNK):
        k = np.arange(k0, min(m + 1, k0 + _CHUNK))
        zk = zf[k % m]
        zc = np.conj(zf[(m - k) % m])
        even = 0.5 * (zk + zc)
        odd = -0.5j * (zk - zc)
        tw = np.exp(-2j * np.pi * k / n).astype(ctype, copy=False)
        np.abs(even + tw * odd, out=out[k0:k0 + len(k)])
    return out
