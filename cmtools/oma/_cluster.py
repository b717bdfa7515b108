"""Stabilisation check and automatic pole clustering (private)."""

from __future__ import annotations

import numpy as np

from cmtools.oma._shapes import mac

__all__ = ["stability", "cluster"]


def stability(per_order, err_f: float, err_zeta: float, err_mac: float):
    """Flag each pole stable against the poles of the previous order.

    A pole is stable when the previous order has a pole within ``err_f`` (relative) in
    frequency, ``err_zeta`` (relative, or 0.002 absolute for tiny damping) in damping and
    ``1 - MAC < err_mac``.

    Returns
    -------
    list of bool arrays, one per order.
    """
    flags = []
    prev = None
    for n, f, z, phi, _ in per_order:
        st = np.zeros(len(f), bool)
        if prev is not None and len(f) and len(prev[1]):
            pf, pz, pphi = prev[1], prev[2], prev[3]
            df = np.abs(f[:, None] - pf[None, :]) / np.maximum(f[:, None], 1e-300)
            dz = np.abs(z[:, None] - pz[None, :]) / np.maximum(np.abs(z[:, None]), 0.002 / err_zeta)
            m = mac(phi, pphi)
            ok = (df < err_f) & (dz < err_zeta) & (1 - m < err_mac)
            st = ok.any(axis=1)
        flags.append(st)
        prev = (n, f, z, phi)
    return flags


def cluster(f, z, phi, order, *, distance: float, min_size: int):
    """Group poles (frequency + shape distance, average linkage), keep the large groups.

    Distance between two poles: ``|f_i - f_j| / max(f_i, f_j) + (1 - MAC_ij)``.

    Returns
    -------
    list of index arrays (members, at most one per order: the one nearest the group's
    median frequency), sorted by frequency.
    """
    n = len(f)
    if n < max(min_size, 2):
        return []
    import scipy.cluster.hierarchy as sch

    d = np.abs(f[:, None] - f[None, :]) / np.maximum(f[:, None], f[None, :])
    d = d + (1 - mac(phi, phi))
    np.fill_diagonal(d, 0.0)
    iu = np.triu_indices(n, 1)
    Z = sch.linkage(np.clip(d[iu], 0, None), method="average")
    lab = sch.fcluster(Z, t=distance, criterion="distance")
    groups = []
    for c in np.unique(lab):
        idx = np.flatnonzero(lab == c)
        fm = np.median(f[idx])
        keep = []
        for o in np.unique(order[idx]):
            j = idx[order[idx] == o]
            keep.append(j[np.argmin(np.abs(f[j] - fm))])
        keep = np.array(keep)
        if len(keep) >= min_size:
            groups.append(keep)
    groups.sort(key=lambda g: np.median(f[g]))
    return groups
