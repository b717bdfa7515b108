"""Frequency-domain decomposition (FDD) and enhanced FDD (EFDD) of the cross-spectral matrix.

The cross-spectral matrix ``G(f)`` (Welch, Hann window, 50 % overlap) is decomposed by SVD
at every frequency; peaks of the first singular value are modes, the first singular vector
at the peak their shape (Brincker, Zhang & Andersen 2001). EFDD (Brincker, Ventura &
Andersen 2001): around each peak the bins whose first singular vector has MAC >=
``mac_bell`` with the peak's shape form the single-degree-of-freedom bell; its inverse FFT
is the mode's correlation function, whose zero crossings give the damped frequency and whose
logarithmic decrement (linear fit of the log of its extrema between ``envelope`` levels)
gives the damping ratio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.signal

from cmtools.errors import field_error
from cmtools.oma._blas import single_blas_thread
from cmtools.oma._checks import as_band, as_data
from cmtools.oma._shapes import mpc, normalise_shape

__all__ = ["FDDResult", "fdd", "singular_value_spectrum"]


def singular_value_spectrum(data, fs_hz, *, resolution_hz: float | None = None,
                            n_values: int | None = None):
    """Singular values of the one-sided cross-spectral matrix at every frequency.

    Parameters
    ----------
    data : array_like, shape (n_channels, n_samples)
    fs_hz : float
        Units: Hz.
    resolution_hz : float, optional
        Bin spacing wanted (segment length = next power of two of ``fs / resolution``);
        default: 64 segments in the record.
    n_values : int, optional
        Singular values returned per frequency (default all).

    Returns
    -------
    frequency_hz : ndarray, shape (F,)
    singular_values : ndarray, shape (F, n_values)
        Units: the channels' squared units per Hz.
    first_vectors : ndarray of complex, shape (F, n_channels)
    """
    y, fs = as_data(data, fs_hz)
    l, n = y.shape
    res = resolution_hz if resolution_hz is not None else fs / max(n // 32, 16)
    if not res > 0:
        raise field_error("resolution_hz", "must be positive", resolution_hz)
    nper = int(2 ** np.ceil(np.log2(max(fs / res, 16))))
    nper = min(nper, int(2 ** np.floor(np.log2(n))))
    step = nper // 2
    starts = np.arange(0, n - nper + 1, step)
    w = scipy.signal.get_window("hann", nper)
    F = nper // 2 + 1
    G = np.zeros((F, l, l), complex)
    chunk = max(1, int(4e6 // (l * F)))
    y0 = y - y.mean(axis=1, keepdims=True)
    for c in range(0, len(starts), chunk):
        seg = np.stack([y0[:, s:s + nper] for s in starts[c:c + chunk]])  # (ns, l, nper)
        X = scipy.fft.rfft(seg * w, axis=2)                                # (ns, l, F)
        Xt = np.ascontiguousarray(X.transpose(2, 1, 0))                    # (F, l, ns)
        G += Xt @ Xt.conj().transpose(0, 2, 1)
    G *= 2.0 / (fs * np.sum(w ** 2) * len(starts))
    G[0] /= 2
    if nper % 2 == 0:
        G[-1] /= 2
    U, s, _ = np.linalg.svd(G)
    k = l if n_values is None else min(int(n_values), l)
    return np.fft.rfftfreq(nper, 1 / fs), s[:, :k], U[:, :, 0]


@dataclass(eq=False)
class FDDResult:
    """Modes from the singular-value spectrum.

    Attributes
    ----------
    frequency_hz : ndarray, shape (m,)
        EFDD damped frequency (zero crossings of the bell's correlation function); the peak
        bin when the bell is too short. Units: Hz.
    peak_frequency_hz : ndarray, shape (m,)
        Frequency of the singular-value peak (FDD). Units: Hz.
    damping_ratio : ndarray, shape (m,)
        EFDD damping (NaN when the bell holds fewer than two usable extrema).
    mpc : ndarray, shape (m,)
    shapes : ndarray of complex, shape (n_channels, m)
    bell_bins : ndarray of int, shape (m,)
        Bins in each mode's bell.
    spectrum_hz : ndarray, shape (F,)
    singular_values : ndarray, shape (F, k)
    channel_names : tuple of str
    """

    frequency_hz: np.ndarray
    peak_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    mpc: np.ndarray
    shapes: np.ndarray
    bell_bins: np.ndarray
    spectrum_hz: np.ndarray
    singular_values: np.ndarray
    channel_names: tuple = ()

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    def to_frame(self):
        """One row per mode: frequency_hz, peak_frequency_hz, damping_ratio, mpc, bell_bins."""
        import pandas as pd

        return pd.DataFrame({"mode": np.arange(1, self.n_modes + 1),
                             "frequency_hz": self.frequency_hz,
                             "peak_frequency_hz": self.peak_frequency_hz,
                             "damping_ratio": self.damping_ratio, "mpc": self.mpc,
                             "bell_bins": self.bell_bins})

    def plot(self, ax=None):
        """Singular values of the cross-spectral matrix (dB) with the picked peaks."""
        from cmtools.oma._plot import singular_value_plot

        return singular_value_plot(self, ax=ax)


def _efdd(fr, s1, U1, k, mac_bell, envelope):
    ref = U1[k]
    m = np.abs(U1.conj() @ ref) ** 2 / (np.sum(np.abs(U1) ** 2, axis=1) * np.vdot(ref, ref).real)
    lo = k
    floor = s1[k] / 100.0            # 20 dB under the peak
    while lo > 1 and m[lo - 1] >= mac_bell and s1[lo - 1] >= floor:
        lo -= 1
    hi = k
    while hi < len(fr) - 2 and m[hi + 1] >= mac_bell and s1[hi + 1] >= floor:
        hi += 1
    bell = np.zeros(len(fr))
    bell[lo:hi + 1] = s1[lo:hi + 1]
    r = np.fft.irfft(bell)
    r = r[: len(r) // 2] / r[0]
    df = fr[1] - fr[0]
    dt = 1.0 / (2 * (len(fr) - 1) * df)
    t = np.arange(len(r)) * dt
    # extrema and zero crossings inside the envelope window
    sgn = np.signbit(r)
    zc = np.flatnonzero(sgn[1:] != sgn[:-1])
    tz = t[zc] - r[zc] * dt / (r[zc + 1] - r[zc])
    ext = []
    for a, b in zip(zc[:-1], zc[1:]):
        j = a + 1 + int(np.argmax(np.abs(r[a + 1:b + 1])))
        ext.append(j)
    ext = np.array(ext, int)
    if ext.size == 0:
        return np.nan, np.nan, hi - lo + 1
    amp = np.abs(r[ext])
    hi_env, lo_env = envelope
    # the first extremum under hi_env to the first one under lo_env
    start = np.flatnonzero(amp <= hi_env)
    if start.size == 0:
        return np.nan, np.nan, hi - lo + 1
    stop = np.flatnonzero((amp < lo_env) & (np.arange(len(amp)) > start[0]))
    end = stop[0] if stop.size else len(amp)
    sel = np.arange(start[0], end)
    if sel.size < 2:
        return np.nan, np.nan, hi - lo + 1
    te = t[ext[sel]]
    slope = np.polyfit(te, np.log(amp[sel]), 1)[0]
    zsel = (tz >= te[0] - 2 * dt) & (tz <= te[-1] + 2 * dt)
    if zsel.sum() >= 3:
        fd = 1.0 / (2 * np.polyfit(np.arange(zsel.sum()), tz[zsel], 1)[0])
    else:
        fd = 1.0 / (2 * np.mean(np.diff(te)))
    sw = -slope / (2 * np.pi * fd)      # zeta / sqrt(1 - zeta^2)
    zeta = sw / np.sqrt(1 + sw ** 2)
    return fd, zeta, hi - lo + 1


def fdd(data, fs_hz, **options) -> "FDDResult":
    with single_blas_thread():
        return _fdd(data, fs_hz, **options)


def _fdd(data, fs_hz, *, band_hz=None, resolution_hz: float | None = None,
        prominence_db: float = 6.0, max_modes: int = 50, mac_bell: float = 0.8,
        envelope=(0.9, 0.1), channel_names=None) -> FDDResult:
    """Modes by FDD peak picking with EFDD frequency and damping.

    Parameters
    ----------
    data : array_like, shape (n_channels, n_samples)
    fs_hz : float
        Units: Hz.
    band_hz : (float, float), optional
        Band searched for peaks (default 0 .. 0.4 fs). Units: Hz.
    resolution_hz : float, optional
        Spectral resolution (default: 64 segments). Units: Hz. Lightly damped modes need
        ``resolution_hz`` well under their half-power bandwidth ``2 zeta f``.
    prominence_db : float
        Peak prominence of the first singular value, dB.
    max_modes : int
    mac_bell : float
        MAC with the peak's singular vector that keeps a bin in the bell.
    envelope : (float, float)
        Correlation-function amplitude window (fractions of r(0)) for the decrement fit.
    channel_names : sequence of str, optional

    Returns
    -------
    FDDResult

    Notes
    -----
    Tones (spikes 10 dB over the 15-bin running median of the first singular value, in dB)
    are kept as peaks of their own but replaced by the running median before the modal peaks
    (prominence ``prominence_db``, at least 3 bins wide) and their bells are taken, so a mesh
    line on a mode's skirt does not become the mode's correlation function.
    """
    y, fs = as_data(data, fs_hz)
    lo, hi = as_band(band_hz, fs)
    if not 0 < mac_bell < 1:
        raise field_error("mac_bell", "must be in (0, 1)", mac_bell)
    scale = y.std(axis=1)
    fr, sv, U1 = singular_value_spectrum(y / scale[:, None], fs, resolution_hz=resolution_hz)
    s1 = sv[:, 0]
    db = 10 * np.log10(np.maximum(s1, 1e-300))
    inband = (fr >= lo) & (fr <= hi)
    # tones: spikes 10 dB over the running median, at most 3 bins wide; removed (median
    # values) before the modal peaks and the EFDD bells are taken
    base = scipy.signal.medfilt(db, 15)
    sp, _ = scipy.signal.find_peaks(db - base, height=10.0)
    sp = sp[inband[sp]]
    clean = db.copy()
    for k in sp:
        clean[max(k - 4, 0):k + 5] = base[max(k - 4, 0):k + 5]
    pk, prop = scipy.signal.find_peaks(np.where(inband, clean, -np.inf),
                                       prominence=prominence_db, width=3)
    if len(pk) > max_modes:
        pk = np.sort(pk[np.argsort(-prop["prominences"])[:max_modes]])
    s1c = 10 ** (clean / 10)
    spikes = set(sp.tolist())
    pk = np.unique(np.concatenate([pk, sp])).astype(int)
    out = [_efdd(fr, s1 if k in spikes else s1c, U1, k, mac_bell, envelope) for k in pk]
    fd = np.array([o[0] if np.isfinite(o[0]) else fr[k] for o, k in zip(out, pk)])
    z = np.array([o[1] for o in out])
    # a peak whose bell's frequency is elsewhere sits on a stronger mode's skirt; of peaks
    # with the same bell frequency the highest stays
    df = fr[1] - fr[0]
    own = np.abs(fd - fr[pk]) <= 3 * df + 2 * np.nan_to_num(np.abs(z)) * fr[pk]
    keep = []
    for j in np.argsort(-s1[pk]):
        if own[j] and all(abs(fd[j] - fd[q]) > 2 * df for q in keep):
            keep.append(j)
    keep = np.sort(np.array(keep, int))
    pk, fd, z = pk[keep], fd[keep], z[keep]
    out = [out[j] for j in keep]
    shapes = U1[pk].T * scale[:, None] if len(pk) else np.zeros((len(scale), 0), complex)
    shapes = normalise_shape(shapes) if len(pk) else shapes
    return FDDResult(frequency_hz=fd, peak_frequency_hz=fr[pk], damping_ratio=z,
                     mpc=mpc(shapes) if len(pk) else np.zeros(0), shapes=shapes,
                     bell_bins=np.array([o[2] for o in out], int), spectrum_hz=fr,
                     singular_values=sv,
                     channel_names=tuple(channel_names) if channel_names is not None else
                     tuple(f"ch{k}" for k in range(y.shape[0])))
