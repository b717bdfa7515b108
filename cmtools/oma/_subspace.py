"""Covariance-driven stochastic subspace identification, all model orders at once (private).

One SVD of the block Toeplitz matrix of output correlations gives the observability matrix
``O = U S^(1/2)`` for the largest order; every smaller order ``n`` uses its first ``n``
columns. The shift equation ``O_up A = O_down`` is solved for all orders from one QR
factorisation ``O_up = Q R``: because ``R`` is upper triangular, the first ``n`` columns of
``O_up`` are ``Q_n R_nn`` and ``A_n = R_nn^-1 (Q^T O_down)_nn`` (Dohler & Mevel 2012, fast
multi-order subspace identification).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from cmtools.oma._shapes import mpc, normalise_shape

__all__ = ["toeplitz", "observability", "poles_all_orders", "poles_at_order"]


def toeplitz(R: np.ndarray, block_rows: int) -> np.ndarray:
    """Block Toeplitz ``T[a, b] = R[i + a - b]`` (a, b = 0..i-1) from lags 1..2i-1.

    Parameters
    ----------
    R : ndarray, shape (>= 2 i, n_channels, n_refs)
    block_rows : int
        ``i``.
    """
    i = block_rows
    l, r = R.shape[1], R.shape[2]
    T = np.empty((i * l, i * r))
    for a in range(i):
        for b in range(i):
            T[a * l:(a + 1) * l, b * r:(b + 1) * r] = R[i + a - b]
    return T


def observability(T: np.ndarray, max_order: int) -> tuple[np.ndarray, np.ndarray]:
    """``(O, singular_values)``: ``O = U_n S_n^(1/2)`` for ``n = max_order``."""
    U, s, _ = scipy.linalg.svd(T, full_matrices=False, check_finite=False,
                               lapack_driver="gesdd")
    n = min(max_order, len(s))
    return U[:, :n] * np.sqrt(s[:n]), s


def _modal(A, C, fs_hz):
    mu, V = np.linalg.eig(A)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.log(mu) * fs_hz
    up = lam.imag > 0
    lam, V = lam[up], V[:, up]
    f = np.abs(lam) / (2 * np.pi)
    zeta = -lam.real / np.abs(lam)
    phi = C @ V
    return f, zeta, phi


def poles_all_orders(O: np.ndarray, n_channels: int, orders, fs_hz: float):
    """Poles of every order in ``orders`` from one observability matrix.

    Returns
    -------
    list of (order, frequency_hz, damping_ratio, shapes, mpc) per order; shapes are
    complex columns normalised to a real unit largest entry.
    """
    l = n_channels
    nmax = max(orders)
    up, down = O[:-l, :nmax], O[l:, :nmax]
    Q, Rq = scipy.linalg.qr(up, mode="economic", check_finite=False)
    M = Q.T @ down
    out = []
    for n in orders:
        A = scipy.linalg.solve_triangular(Rq[:n, :n], M[:n, :n], check_finite=False)
        f, z, phi = _modal(A, O[:l, :n], fs_hz)
        phi = normalise_shape(phi) if phi.size else phi
        out.append((n, f, z, phi, mpc(phi) if phi.size else np.zeros(0)))
    return out


def poles_at_order(O: np.ndarray, n_channels: int, order: int, fs_hz: float):
    """``(frequency_hz, damping_ratio, shapes)`` at one order (plain least squares)."""
    l = n_channels
    A = np.linalg.lstsq(O[:-l, :order], O[l:, :order], rcond=None)[0]
    f, z, phi = _modal(A, O[:l, :order], fs_hz)
    return f, z, normalise_shape(phi) if phi.size else phi
