"""Filter-path responses of wavelet-packet nodes (private).

Conventions
-----------
A node at level ``L`` is reached by ``L`` filter steps; its *natural* index ``r`` has the
step bits from the most significant (first step) down, 0 = low-pass ('a'), 1 = high-pass
('d'). Its *frequency* position ``b`` (0 = lowest band) is the inverse Gray code:
``r = b ^ (b >> 1)`` (PyWavelets' ``order="freq"``).

The node's equivalent analysis filter at the input rate is
``H_eq(w) = prod_j H_{p_j}(2^(j-1) w)``; with orthonormal filters (``sum h^2 = 1``) the
normalised power gain ``g(f) = |H_eq|^2 / 2^L`` satisfies ``sum over nodes g = 1``: a tone at
``f`` puts the fraction ``g_node(f)`` of its power into each node (time average).
"""

from __future__ import annotations

import numpy as np
import pywt
import scipy.fft

try:  # numba is a dependency; the fallback keeps the module importable without it
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*args, **kwargs):
        def wrap(f):
            return f
        return wrap(args[0]) if args and callable(args[0]) else wrap

__all__ = ["natural_index", "path_of", "freq_positions", "power_gain_grid", "lo_power_table",
           "node_amplitude_gain", "path_bits", "effective_band", "complex_responses"]


def natural_index(b: np.ndarray | int, level: int):
    """Natural (filter-bank) index of the node at frequency position ``b``."""
    b = np.asarray(b)
    return b ^ (b >> 1)


def freq_positions(level: int) -> np.ndarray:
    """Frequency position of each natural index at ``level`` (inverse of natural_index)."""
    n = 1 << level
    pos = np.empty(n, dtype=np.int64)
    pos[natural_index(np.arange(n), level)] = np.arange(n)
    return pos


def path_bits(r: int, level: int) -> np.ndarray:
    """Filter bits of natural index ``r``, first step first (0 = low, 1 = high)."""
    return np.array([(r >> (level - 1 - j)) & 1 for j in range(level)], dtype=np.int64)


def path_of(r: int, level: int) -> str:
    """PyWavelets path string ('a'/'d' per step) of natural index ``r``."""
    return "".join("ad"[bit] for bit in path_bits(r, level))


def _filters(wavelet: pywt.Wavelet):
    return np.asarray(wavelet.dec_lo, float), np.asarray(wavelet.dec_hi, float)


def power_gain_grid(wavelet: pywt.Wavelet, level: int, naturals, n_grid: int) -> np.ndarray:
    """Normalised power gains ``g`` of the given nodes on ``f = m fs / (2 n_grid)``,
    ``m = 0 .. n_grid`` (0 .. fs/2). Shape ``(len(naturals), n_grid + 1)``."""
    lo, hi = _filters(wavelet)
    full = 2 * n_grid
    plo = np.abs(scipy.fft.fft(lo, full)) ** 2
    phi = np.abs(scipy.fft.fft(hi, full)) ** 2
    m = np.arange(n_grid + 1)
    out = np.ones((len(naturals), n_grid + 1))
    for q, r in enumerate(naturals):
        for j, bit in enumerate(path_bits(int(r), level)):
            idx = (m << j) % full
            out[q] *= (phi if bit else plo)[idx] / 2.0
    return out


def effective_band(freq: np.ndarray, gain: np.ndarray, fraction: float):
    """Effective band of one node from its power gain on a uniform grid.

    The band is the hull of the highest-gain frequencies that together hold ``fraction``
    of the response energy (all ``f`` with ``gain(f) >= threshold``): a tone inside it puts
    at least ``threshold`` of its power into the node. Also the -3 dB edges around the
    maximum. Returns ``(low, high, threshold, low_3db, high_3db, peak_hz)``.
    """
    order = np.argsort(gain)[::-1]
    cum = np.cumsum(gain[order])
    k = int(np.searchsorted(cum, fraction * cum[-1]))
    thr = float(gain[order[min(k, len(order) - 1)]])
    above = np.flatnonzero(gain >= thr)
    i, j = int(above[0]), int(above[-1])
    low = freq[i] if i == 0 else float(np.interp(thr, [gain[i - 1], gain[i]], [freq[i - 1], freq[i]]))
    high = freq[j] if j == len(gain) - 1 else float(
        np.interp(thr, [gain[j + 1], gain[j]], [freq[j + 1], freq[j]]))
    ip = int(np.argmax(gain))
    half = gain[ip] / 2.0
    i = ip
    while i > 0 and gain[i - 1] >= half:
        i -= 1
    lo3 = freq[0] if i == 0 else float(np.interp(half, [gain[i - 1], gain[i]], [freq[i - 1], freq[i]]))
    k = ip
    while k < len(gain) - 1 and gain[k + 1] >= half:
        k += 1
    hi3 = freq[-1] if k == len(gain) - 1 else float(
        np.interp(half, [gain[k + 1], gain[k]], [freq[k + 1], freq[k]]))
    return float(low), float(high), thr, float(lo3), float(hi3), float(freq[ip])


def _autocorrelation(h: np.ndarray) -> np.ndarray:
    return np.correlate(h, h, mode="full")[len(h) - 1:]


@njit(cache=True)
def _cos_poly_table(r, n_grid):  # pragma: no cover - compiled
    """|H(2 pi m / n_grid)|^2 for m = 0 .. n_grid // 2, from the autocorrelation r."""
    nh = n_grid // 2 + 1
    out = np.empty(nh)
    nr = r.shape[0]
    step = 2.0 * np.pi / n_grid
    cs, sn = np.cos(step), np.sin(step)
    c1, s1 = 1.0, 0.0
    for m in range(nh):
        if (m & 255) == 0:  # rotation recurrence for cos(step m), re-seeded
            c1, s1 = np.cos(step * m), np.sin(step * m)
        # Clenshaw: s = r0 + 2 sum_t r_t T_t(c1)
        b1 = 0.0
        b2 = 0.0
        for t in range(nr - 1, 0, -1):
            b0 = 2.0 * r[t] + 2.0 * c1 * b1 - b2
            b2 = b1
            b1 = b0
        out[m] = r[0] + c1 * b1 - b2
        c1, s1 = c1 * cs - s1 * sn, s1 * cs + c1 * sn
    return out


def lo_power_table(wavelet: pywt.Wavelet, n_grid: int) -> np.ndarray:
    """``|H_lo(2 pi m / n_grid)|^2`` for ``m = 0 .. n_grid // 2`` (the high-pass of an
    orthogonal wavelet is the alternating flip: ``|H_hi(w)|^2 = |H_lo(w + pi)|^2``)."""
    lo, _ = _filters(wavelet)
    return _cos_poly_table(_autocorrelation(lo), n_grid)


@njit(cache=True)
def _node_gain_kernel(table, n_grid, bits, k0, k1, coef_abs, m_coef, scale, out):  # pragma: no cover
    half = n_grid // 2
    nb = bits.shape[0]
    # index of level j's factor is (k * 2^j + shift_j) mod n_grid: advanced incrementally
    idx = np.empty(nb, dtype=np.int64)
    inc = np.empty(nb, dtype=np.int64)
    for j in range(nb):
        inc[j] = (1 << j) % n_grid
        idx[j] = ((k0 % n_grid) * inc[j]) % n_grid
        if bits[j] == 1:  # |H_hi(w)|^2 = |H_lo(w + pi)|^2 (alternating flip, exact)
            idx[j] = (idx[j] + half) % n_grid
    u = k0 % m_coef
    for k in range(k0, k1):
        g = 1.0
        for j in range(nb):
            m = idx[j]
            if m > half:
                m = n_grid - m
            g *= table[m]
            idx[j] += inc[j]
            if idx[j] >= n_grid:
                idx[j] -= n_grid
        uu = m_coef - u if 2 * u > m_coef else u
        out[k - k0] = coef_abs[uu] * np.sqrt(g) * scale
        u += 1
        if u == m_coef:
            u = 0


def node_amplitude_gain(table, n_grid, bits, k0, k1, coef_abs, m_coef, scale, out):
    """Fill ``out[k - k0] = |C(k mod M)| |Phi(k)| scale`` for full-grid bins ``k0 <= k < k1``."""
    _node_gain_kernel(table, int(n_grid), bits, int(k0), int(k1), coef_abs, int(m_coef),
                      float(scale), out)


def complex_responses(wavelet: pywt.Wavelet, n: int):
    """Complex DFTs (length ``n``, rfft bins) of the analysis filters, each divided by sqrt 2,
    and the filters' centres of energy (samples) for time alignment."""
    lo, hi = _filters(wavelet)
    hl = scipy.fft.rfft(lo, n) / np.sqrt(2.0)
    hh = scipy.fft.rfft(hi, n) / np.sqrt(2.0)
    t = np.arange(len(lo))
    return hl, hh, float(np.sum(t * lo ** 2) / np.sum(lo ** 2)), float(np.sum(t * hi ** 2) / np.sum(hi ** 2))
