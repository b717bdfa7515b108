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
