"""One BLAS thread for the small dense problems of OMA (private).

The Toeplitz SVDs, QR and eigenproblems here are a few hundred rows: threading gains nothing
on them, and on a loaded machine OpenBLAS threads that spin-wait for a busy core make a
228 x 228 SVD 50 times slower (1.4 s instead of 0.03 s measured on 2 shared cores).
"""

from __future__ import annotations

import contextlib

__all__ = ["single_blas_thread"]


@contextlib.contextmanager
def single_blas_thread():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield
