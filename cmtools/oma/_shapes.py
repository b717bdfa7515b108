"""Mode-shape measures (private): MAC and modal phase collinearity."""

from __future__ import annotations

import numpy as np

__all__ = ["mac", "mpc", "normalise_shape"]


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between the columns of ``a`` and ``b`` (0..1).

    ``MAC_ij = |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j))``; 1-D inputs give a scalar.
    """
    a2 = np.atleast_2d(a.T).T if a.ndim == 1 else a
    b2 = np.atleast_2d(b.T).T if b.ndim == 1 else b
    num = np.abs(a2.conj().T @ b2) ** 2
    den = np.outer(np.real(np.einsum("ij,ij->j", a2.conj(), a2)),
                   np.real(np.einsum("ij,ij->j", b2.conj(), b2)))
    out = num / np.where(den > 0, den, np.inf)
    return float(out[0, 0]) if a.ndim == 1 and b.ndim == 1 else out


def mpc(phi: np.ndarray) -> np.ndarray:
    """Modal phase collinearity of complex shapes (columns), 0 (scattered) .. 1 (real mode).

    ``MPC = (l1 - l2)^2 / (l1 + l2)^2`` with ``l1 >= l2`` the eigenvalues of the 2x2 matrix
    of the real and imaginary parts (Pappa et al. 1993).
    """
    p = phi[:, None] if phi.ndim == 1 else phi
    re, im = p.real, p.imag
    sxx = np.einsum("ij,ij->j", re, re)
    syy = np.einsum("ij,ij->j", im, im)
    sxy = np.einsum("ij,ij->j", re, im)
    tr = sxx + syy
    det = sxx * syy - sxy ** 2
    disc = np.sqrt(np.clip(tr ** 2 / 4 - det, 0, None))
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(tr > 0, (l1 - l2) ** 2 / np.where(tr > 0, tr, 1) ** 2, 0.0)
    return float(out[0]) if phi.ndim == 1 else out


def normalise_shape(phi: np.ndarray) -> np.ndarray:
    """Rotate complex shapes (columns) so the largest entry is real positive, scale it to 1."""
    p = phi[:, None] if phi.ndim == 1 else phi
    idx = np.argmax(np.abs(p), axis=0)
    ref = p[idx, np.arange(p.shape[1])]
    ref = np.where(ref == 0, 1, ref)
    out = p / ref
    return out[:, 0] if phi.ndim == 1 else out
