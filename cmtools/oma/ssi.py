"""Covariance-driven stochastic subspace identification (SSI-cov) with automatic clustering.

The record is split into frequency bands whose upper/lower edge ratio is at most
``band_ratio``; each band is high-passed (4th-order Butterworth, zero phase: its poles are
damped 38 % and more, outside ``zeta_max``), decimated to about 3.2 times its upper edge
(polyphase FIR, no poles) and identified with block rows enough for two periods of its
lower edge. Per band: one SVD of the block Toeplitz matrix, all orders from its truncations
(:mod:`cmtools.oma._subspace`), a stability check between consecutive orders, and average-
linkage clustering of the stable poles on ``|df|/f + 1 - MAC``. Groups holding a pole at
``min_fraction`` of the orders or more are modes; their frequency and damping are the
group medians. Uncertainty: batch means (Reynders et al. 2008) - the record is cut into
``n_batches`` contiguous batches, each identified at the band's largest order, the pole
matching each mode taken, and ``std / sqrt(n_batches)`` reported.

References
----------
Peeters & De Roeck (1999), Reference-based stochastic subspace identification for output-only
modal analysis, MSSP 13(6). Dohler & Mevel (2012), Fast multi-order computation of system
matrices in subspace-based system identification, Control Eng. Practice 20(9).
Reynders, Pintelon & De Roeck (2008), Uncertainty bounds on modal parameters obtained from
stochastic subspace identification, MSSP 22(4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.signal

from cmtools.errors import field_error
from cmtools.oma._checks import as_band, as_data, as_int
from cmtools.oma._blas import single_blas_thread
from cmtools.oma._cluster import cluster, stability
from cmtools.oma._correlation import correlations, line_free_correlations
from cmtools.oma._shapes import mac
from cmtools.oma._subspace import observability, poles_all_orders, toeplitz

__all__ = ["SSIResult", "ssi_cov", "plan_bands"]


@dataclass(eq=False)
class SSIResult:
    """Poles of every order, the stabilisation flags and the clustered modes.

    Attributes
    ----------
    frequency_hz, damping_ratio, frequency_std_hz, damping_std : ndarray, shape (m,)
        Modes (cluster medians) and their batch-means standard errors (NaN when fewer than
        three batches held the mode). Units: Hz (frequencies), dimensionless (damping).
    mpc : ndarray, shape (m,)
        Modal phase collinearity of each mode's shape (1 = real mode).
    shapes : ndarray of complex, shape (n_channels, m)
        Mode shapes at the channels, in the channels' units, largest entry 1.
    n_poles : ndarray of int, shape (m,)
        Orders at which the mode's cluster holds a pole.
    band_index : ndarray of int, shape (m,)
    poles : dict of ndarray
        Every pole: ``order, frequency_hz, damping_ratio, mpc, stable, cluster, band``
        (cluster = mode index or -1).
    bands : list of dict
        Per band: ``low_hz, high_hz, fs_hz, block_rows, max_order``.
    channel_names : tuple of str
    spectrum_hz, spectrum_sv : ndarray or None
        First singular value of the cross-spectral matrix (for the plot). Units: Hz and the
        channels' squared units per Hz.
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    frequency_std_hz: np.ndarray
    damping_std: np.ndarray
    mpc: np.ndarray
    shapes: np.ndarray
    n_poles: np.ndarray
    band_index: np.ndarray
    poles: dict
    bands: list
    channel_names: tuple = ()
    spectrum_hz: np.ndarray | None = None
    spectrum_sv: np.ndarray | None = None
    settings: dict = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    def to_frame(self):
        """One row per mode: frequency_hz, damping_ratio, their standard errors, mpc, n_poles."""
        import pandas as pd

        return pd.DataFrame({
            "mode": np.arange(1, self.n_modes + 1), "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio, "frequency_std_hz": self.frequency_std_hz,
            "damping_std": self.damping_std, "mpc": self.mpc, "n_poles": self.n_poles})

    def poles_frame(self):
        """Every pole of every order (the stabilisation diagram as a table)."""
        import pandas as pd

        return pd.DataFrame(self.poles)

    def plot(self, ax=None, *, labels=None):
        """Stabilisation diagram (order against frequency) over the singular-value spectrum.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        labels : sequence of str, optional
            One label per mode (e.g. ``mode`` / ``harmonic``), drawn as marker colour.

        Returns
        -------
        matplotlib Axes
        """
        from cmtools.oma._plot import stabilisation_diagram

        return stabilisation_diagram(self, ax=ax, labels=labels)


def plan_bands(low_hz: float, high_hz: float, fs_hz: float, *, band_ratio: float = 8.0,
               max_order: int = 100, n_channels: int = 1, block_rows: int | None = None,
               periods: float = 2.0, max_size: int = 1200):
    """Frequency bands, decimated rates and block rows for :func:`ssi_cov`.

    Parameters
    ----------
    low_hz, high_hz : float
        Band of interest. Units: Hz.
    fs_hz : float
        Sample rate. Units: Hz.
    band_ratio : float
        Largest upper/lower edge ratio of one band.
    max_order : int
    n_channels : int
    block_rows : int, optional
        Fixed block rows for every band (default: enough for ``periods`` periods of each
        band's lower edge, and for ``max_order``, at most ``max_size / n_channels``).

    Returns
    -------
    list of dict with ``low_hz, high_hz, decimation, fs_hz, highpass_hz, block_rows,
    max_order``.
    """
    lo = low_hz if low_hz > 0 else high_hz / band_ratio
    nb = max(1, math.ceil(math.log(high_hz / lo) / math.log(band_ratio) - 1e-9))
    edges = lo * (high_hz / lo) ** (np.arange(nb + 1) / nb)
    if low_hz <= 0:
        edges[0] = 0.0
    out = []
    for k in range(nb):
        a, b = float(edges[k]), float(edges[k + 1])
        q = max(1, int(fs_hz / (3.2 * b)))
        fsb = fs_hz / q
        ref = max(a, b / band_ratio)
        if block_rows is None:
            i = max(math.ceil(max_order / n_channels) + 1, math.ceil(periods * fsb / ref))
            i = min(i, max(max_size // n_channels, math.ceil(max_order / n_channels) + 1))
        else:
            i = block_rows
        out.append({"low_hz": a, "high_hz": b, "decimation": q, "fs_hz": fsb,
                    "highpass_hz": a / 1.5 if a > 0 else 0.0, "block_rows": int(i),
                    "max_order": int(min(max_order, i * n_channels))})
    return out


def _prepare(y, fs, band):
    if band["highpass_hz"] > 0:
        sos = scipy.signal.butter(4, band["highpass_hz"], "highpass", fs=fs, output="sos")
        y = scipy.signal.sosfiltfilt(sos, y, axis=1)
    q = band["decimation"]
    if q > 1:
        y = scipy.signal.resample_poly(y, 1, q, axis=1)
    return y


def _batch_std(Tb_list, block_rows, order, l, fsb, f_modes, phi_modes):
    """Batch-means standard errors of frequency and damping of each mode."""
    m = len(f_modes)
    fb = np.full((len(Tb_list), m), np.nan)
    zb = np.full((len(Tb_list), m), np.nan)
    for b, T in enumerate(Tb_list):
        O, _ = observability(T, order)
        _, f, z, phi, _ = poles_all_orders(O, l, [min(order, O.shape[1])], fsb)[0]
        if not len(f):
            continue
        d = np.abs(f[None, :] - f_modes[:, None]) / f_modes[:, None] + (1 - mac(phi_modes, phi))
        for j in range(m):
            k = int(np.argmin(d[j]))
            if abs(f[k] - f_modes[j]) / f_modes[j] < 0.05 and d[j, k] < 0.3:
                fb[b, j], zb[b, j] = f[k], z[k]
    nf = np.sum(np.isfinite(fb), axis=0)
    with np.errstate(invalid="ignore"):
        fs_ = np.where(nf >= 3, np.nanstd(fb, axis=0, ddof=1) / np.sqrt(np.maximum(nf, 1)), np.nan)
        zs_ = np.where(nf >= 3, np.nanstd(zb, axis=0, ddof=1) / np.sqrt(np.maximum(nf, 1)), np.nan)
    return fs_, zs_


def ssi_cov(data, fs_hz, **options) -> "SSIResult":
    with single_blas_thread():
        return _ssi_cov(data, fs_hz, **options)


def _ssi_cov(data, fs_hz, *, band_hz=None, max_order: int = 100, order_step: int = 2,
            block_rows: int | None = None, band_ratio: float = 8.0, n_batches: int = 10,
            zeta_max: float = 0.2, err_f: float = 0.01, err_zeta: float = 0.1,
            err_mac: float = 0.02, cluster_distance: float = 0.02, min_fraction: float = 0.3,
            channel_names=None, spectrum: bool = True, remove_lines: bool = True) -> SSIResult:
    """Modes of a multichannel output-only record by SSI-cov with automatic clustering.

    Parameters
    ----------
    data : array_like, shape (n_channels, n_samples)
        Responses (any consistent units per channel; channels are scaled to unit standard
        deviation inside, shapes are returned in the channels' units).
    fs_hz : float
        Sample rate. Units: Hz.
    band_hz : (float, float), optional
        Band in which modes are reported (default 0 .. 0.4 fs). Units: Hz.
    max_order : int
        Largest model order (state dimension); orders ``order_step .. max_order``.
    order_step : int
    block_rows : int, optional
        Block rows ``i`` of the Toeplitz matrix (lags 1 .. 2i-1); default per band, see
        :func:`plan_bands`.
    band_ratio : float
        Largest upper/lower edge ratio of one identification band.
    n_batches : int
        Contiguous batches for the batch-means uncertainty (1: none).
    zeta_max : float
        Poles damped more are not physical. Dimensionless.
    err_f, err_zeta, err_mac : float
        Stability limits between consecutive orders (relative frequency, relative damping,
        1 - MAC).
    cluster_distance : float
        Cut of the average-linkage tree on ``|df|/f + 1 - MAC``.
    min_fraction : float
        A cluster is a mode when it holds a pole at this fraction of the orders.
    channel_names : sequence of str, optional
    spectrum : bool
        Also compute the first singular value of the cross-spectral matrix (for the plot).
    remove_lines : bool
        Take the correlations from the cross-spectral matrix with its spectral lines
        (periodic components: mesh, shaft and tooth-deviation orders, any tone) interpolated
        away (:func:`cmtools.oma._correlation.line_free_correlations`), so that SSI sees the
        broadband response of the modes only. A line the removal leaves (a modulated one)
        can still give a pole; :func:`natural_frequencies` labels those.

    Returns
    -------
    SSIResult

    Raises
    ------
    InputError
        Bad data, band or settings.
    """
    y, fs = as_data(data, fs_hz)
    lo, hi = as_band(band_hz, fs)
    max_order = as_int(max_order, "max_order", 2)
    order_step = as_int(order_step, "order_step", 1)
    n_batches = as_int(n_batches, "n_batches", 1)
    if block_rows is not None:
        block_rows = as_int(block_rows, "block_rows", 2)
    if not 0 < zeta_max < 1:
        raise field_error("zeta_max", "must be in (0, 1)", zeta_max)
    if not band_ratio > 1.5:
        raise field_error("band_ratio", "must be > 1.5", band_ratio)
    l = y.shape[0]
    if channel_names is not None and len(channel_names) != l:
        raise field_error("channel_names", f"must name the {l} channels", len(channel_names))
    scale = y.std(axis=1)
    y = (y - y.mean(axis=1, keepdims=True)) / scale[:, None]
    bands = plan_bands(lo, hi, fs, band_ratio=band_ratio, max_order=max_order, n_channels=l,
                       block_rows=block_rows)
    P = {k: [] for k in ("order", "frequency_hz", "damping_ratio", "mpc", "stable", "cluster",
                         "band")}
    modes = []
    for bi, band in enumerate(bands):
        yb = _prepare(y, fs, band)
        i, fsb = band["block_rows"], band["fs_hz"]
        if yb.shape[1] < 20 * i:
            raise field_error("data", f"must be longer for the band {band['low_hz']:.3g}-"
                              f"{band['high_hz']:.3g} Hz (>= {20 * i * band['decimation']} "
                              "samples)", y.shape[1])
        nbat = min(n_batches, yb.shape[1] // (20 * i))
        nbat = nbat if nbat >= 3 else 1
        if remove_lines:
            R, Rb, share = line_free_correlations(yb, 2 * i, n_batches=nbat)
            band["lines_removed_share"] = round(share, 4)
        else:
            R, Rb = correlations(yb, 2 * i, n_batches=nbat)
        nmax = band["max_order"]
        O, _ = observability(toeplitz(R, i), nmax)
        nmax = O.shape[1]
        orders = list(range(order_step, nmax + 1, order_step))
        per = poles_all_orders(O, l, orders, fsb)
        flags = stability(per, err_f, err_zeta, err_mac)
        pf, pz, pphi, pord, pst, pm = [], [], [], [], [], []
        for (n, f, z, phi, mp), st in zip(per, flags):
            ok = (z < zeta_max) & (z > -0.002) & (f < fsb / 2)
            pf.append(f[ok]); pz.append(z[ok]); pphi.append(phi[:, ok]); pm.append(mp[ok])
            pord.append(np.full(ok.sum(), n)); pst.append(st[ok])
        pf, pz, pm = np.concatenate(pf), np.concatenate(pz), np.concatenate(pm)
        pord, pst = np.concatenate(pord), np.concatenate(pst)
        pphi = np.concatenate(pphi, axis=1)
        lab = np.full(len(pf), -1)
        cand = np.flatnonzero(pst & (pf >= band["low_hz"] * 0.98) & (pf <= band["high_hz"] * 1.02))
        groups = cluster(pf[cand], pz[cand], pphi[:, cand], pord[cand],
                         distance=cluster_distance,
                         min_size=max(3, int(math.ceil(min_fraction * len(orders)))))
        band_modes = []
        for g in groups:
            idx = cand[g]
            fm = float(np.median(pf[idx]))
            if not band["low_hz"] <= fm < band["high_hz"] and not (bi == len(bands) - 1 and fm <= hi):
                continue
            rep = idx[np.argmin(np.abs(pf[idx] - fm))]
            band_modes.append({"f": fm, "z": float(np.median(pz[idx])), "phi": pphi[:, rep],
                               "mpc": float(pm[rep]), "n": len(idx), "band": bi, "idx": idx})
        if band_modes and nbat >= 3:
            Tb = [toeplitz(Rb[b], i) for b in range(nbat)]
            fstd, zstd = _batch_std(Tb, i, nmax, l, fsb, np.array([m["f"] for m in band_modes]),
                                    np.stack([m["phi"] for m in band_modes], axis=1))
        else:
            fstd = zstd = np.full(len(band_modes), np.nan)
        for m, a, b in zip(band_modes, fstd, zstd):
            m["fstd"], m["zstd"] = float(a), float(b)
            lab[np.isin(np.arange(len(pf)), m["idx"])] = len(modes)
            modes.append(m)
        keep = (pf >= band["low_hz"]) & (pf < band["high_hz"]) | (bi == len(bands) - 1) & (pf <= hi)
        for key, val in (("order", pord), ("frequency_hz", pf), ("damping_ratio", pz),
                         ("mpc", pm), ("stable", pst), ("cluster", lab)):
            P[key].append(val[keep])
        P["band"].append(np.full(keep.sum(), bi))
    P = {k: np.concatenate(v) for k, v in P.items()}
    order = np.argsort([m["f"] for m in modes], kind="stable")
    remap = np.full(len(modes) + 1, -1)
    remap[order] = np.arange(len(modes))
    P["cluster"] = np.where(P["cluster"] >= 0, remap[P["cluster"]], -1)
    modes = [modes[j] for j in order]
    shapes = (np.stack([m["phi"] for m in modes], axis=1) * scale[:, None]) if modes \
        else np.zeros((l, 0), complex)
    if modes:
        from cmtools.oma._shapes import normalise_shape
        shapes = normalise_shape(shapes)
    sf = sv = None
    if spectrum:
        from cmtools.oma.fdd import singular_value_spectrum
        res_hz = max(lo / 8 if lo > 0 else 0, fs / 2 ** 15, fs / (y.shape[1] / 8))
        sf, svals, _ = singular_value_spectrum(y * scale[:, None], fs, resolution_hz=res_hz,
                                               n_values=1)
        sv = svals[:, 0]
    return SSIResult(
        frequency_hz=np.array([m["f"] for m in modes]),
        damping_ratio=np.array([m["z"] for m in modes]),
        frequency_std_hz=np.array([m["fstd"] for m in modes]),
        damping_std=np.array([m["zstd"] for m in modes]),
        mpc=np.array([m["mpc"] for m in modes]), shapes=shapes,
        n_poles=np.array([m["n"] for m in modes], int),
        band_index=np.array([m["band"] for m in modes], int), poles=P, bands=bands,
        channel_names=tuple(channel_names) if channel_names is not None else
        tuple(f"ch{k}" for k in range(l)),
        spectrum_hz=sf, spectrum_sv=sv,
        settings={"max_order": max_order, "order_step": order_step, "n_batches": n_batches,
                  "zeta_max": zeta_max, "err_f": err_f, "err_zeta": err_zeta,
                  "err_mac": err_mac, "cluster_distance": cluster_distance,
                  "min_fraction": min_fraction, "band_hz": (lo, hi),
                  "remove_lines": remove_lines})
