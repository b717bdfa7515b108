"""Output correlation functions of a multichannel record (private).

``R_k = E[y(t + k) y(t)^T]`` for lags ``k = 0 .. n_lags-1``, by overlap-save FFT on blocks:
each block ``x`` (length ``L``) is correlated with the block extended by the next
``n_lags - 1`` samples ``z``; with an FFT length ``>= L + n_lags`` no product wraps, so the
block sums add up to the exact lag products ``sum_t y_i(t + k) y_j(t)`` over the record,
divided by ``N - k`` (unbiased). The record can be cut into batches whose correlations are
returned apart (for the batch-means uncertainty of the modal estimates).
"""

from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.signal

__all__ = ["correlations"]


def correlations(y: np.ndarray, n_lags: int, *, n_batches: int = 1, block: int | None = None,
                 refs: np.ndarray | None = None):
    """Unbiased output correlations, whole record and per batch.

    Parameters
    ----------
    y : ndarray, shape (n_channels, n_samples)
    n_lags : int
        Lags 0 .. n_lags-1 (samples).
    n_batches : int
        Contiguous batches whose correlations are also returned.
    block : int, optional
        FFT block length (default: 8 n_lags, at least 4096).
    refs : ndarray of int, optional
        Reference channels (columns of R); default all.

    Returns
    -------
    R : ndarray, shape (n_lags, n_channels, n_refs)
    R_batches : ndarray, shape (n_batches, n_lags, n_channels, n_refs)
    """
    l, n = y.shape
    refs = np.arange(l) if refs is None else np.asarray(refs)
    L = block or max(4096, 8 * n_lags)
    nfft = scipy.fft.next_fast_len(L + n_lags, real=True)
    edges = np.linspace(0, n, n_batches + 1).astype(int)
    sums = np.zeros((n_batches, n_lags, l, len(refs)))
    counts = np.zeros((n_batches, n_lags))
    for b in range(n_batches):
        lo, hi = edges[b], edges[b + 1]
        acc = np.zeros((l, len(refs), nfft // 2 + 1), complex)
        for s in range(lo, hi, L):
            e = min(s + L, hi)
            X = scipy.fft.rfft(y[refs, s:e], nfft, axis=1)
            Z = scipy.fft.rfft(y[:, s:min(e + n_lags - 1, n)], nfft, axis=1)
            acc += Z[:, None, :] * X.conj()[None, :, :]
        r = scipy.fft.irfft(acc, nfft, axis=2)[:, :, :n_lags]
        sums[b] = np.moveaxis(r, 2, 0)
        # products y(t+k) y(t) with t in the batch and t + k < n
        k = np.arange(n_lags)
        counts[b] = np.clip(np.minimum(hi, n - k) - lo, 1, None)
    R = sums.sum(axis=0) / counts.sum(axis=0)[:, None, None]
    Rb = sums / counts[:, :, None, None]
    return R, Rb


def line_free_correlations(y: np.ndarray, n_lags: int, *, n_batches: int = 1,
                           nperseg: int | None = None, threshold_db: float = 6.0,
                           median_bins: int = 9):
    """Correlations from the cross-spectral matrix with its spectral lines interpolated away.

    Welch segments (Hann, 50 % overlap, ``nperseg`` samples, default the power of two under
    ``n / 8``, at most 32768); lines are bins of the summed
    auto-spectra more than ``threshold_db`` over their ``median_bins`` running median (and
    one bin either side): a periodic component occupies the window's main lobe (4 bins),
    a mode with half-power bandwidth ``2 zeta f`` much wider than ``median_bins`` bins is not
    flagged. The flagged bins of every batch's matrix are linearly interpolated (complex,
    entrywise) between their unflagged neighbours; the inverse FFT divided by the window's
    autocorrelation gives unbiased correlations for lags much shorter than ``nperseg``.

    Returns
    -------
    R, R_batches : as :func:`correlations`
    flagged_share : float
        Fraction of the bins replaced.
    """
    l, n = y.shape
    nper = int(nperseg) if nperseg else \
        int(2 ** np.floor(np.log2(min(max(n // 8, 8 * n_lags), 32768))))
    nper = max(nper, 4 * n_lags)
    step = nper // 2
    starts = np.arange(0, n - nper + 1, step)
    w = np.hanning(nper + 2)[1:-1]
    F = nper // 2 + 1
    chunk = max(1, int(2e6 // (l * F)))
    P = np.zeros(F)
    for c in range(0, len(starts), chunk):
        seg = np.stack([y[:, s:s + nper] for s in starts[c:c + chunk]]) * w
        X = scipy.fft.rfft(seg, axis=2)
        P += np.sum(np.abs(X) ** 2, axis=(0, 1))
    db = 10 * np.log10(np.maximum(P, 1e-300))
    flag = np.zeros(F, bool)
    cur = db.copy()
    for _ in range(3):        # a strong line's sidelobes lift the median: flag, fill, again
        new = cur - scipy.signal.medfilt(cur, median_bins) > threshold_db
        for _ in range(2):    # two bins either side
            new[1:] |= new[:-1].copy()
            new[:-1] |= new[1:].copy()
        new[0] = False
        if not (new & ~flag).any():
            break
        flag |= new
        ok = np.flatnonzero(~flag)
        cur = np.interp(np.arange(F), ok, db[ok])
    good = np.flatnonzero(~flag)
    bad = np.flatnonzero(flag)
    if bad.size and good.size:      # linear interpolation weights between good neighbours
        pos = np.searchsorted(good, bad)
        left = good[np.clip(pos - 1, 0, len(good) - 1)]
        right = good[np.clip(pos, 0, len(good) - 1)]
        span = np.where(right > left, right - left, 1)
        wr = np.clip((bad - left) / span, 0.0, 1.0)
    Wk = np.array([np.dot(w[k:], w[:nper - k]) for k in range(n_lags)])
    edges = np.linspace(0, len(starts), n_batches + 1).astype(int)
    Rb = np.zeros((n_batches, n_lags, l, l))
    counts = np.zeros(n_batches)
    for b in range(n_batches):
        G = np.zeros((F, l, l), complex)
        for c in range(edges[b], edges[b + 1], chunk):
            idx = starts[c:min(c + chunk, edges[b + 1])]
            seg = np.stack([y[:, s:s + nper] for s in idx]) * w
            X = np.ascontiguousarray(scipy.fft.rfft(seg, axis=2).transpose(2, 1, 0))
            G += X @ X.conj().transpose(0, 2, 1)
        if bad.size and good.size:
            Gf = G.reshape(F, -1)
            Gf[bad] = (1 - wr)[:, None] * Gf[left] + wr[:, None] * Gf[right]
        r = scipy.fft.irfft(G, nper, axis=0)[:n_lags]
        ns = edges[b + 1] - edges[b]
        counts[b] = ns
        Rb[b] = r / (max(ns, 1) * Wk[:, None, None])
    R = np.tensordot(counts / counts.sum(), Rb, axes=1)
    return R, Rb, float(flag.mean())
