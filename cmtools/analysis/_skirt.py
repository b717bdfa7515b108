"""Load-modulation skirts of mesh lines: a hypothesis family of identify (private).

A mesh force carries the torque it transmits, so every mesh line ``A cos(2 pi f_c t + phi)``
of a record is amplitude-modulated by ``m(t) = L(t) / mean(L)`` for a load channel ``L``.
Windowed over the record, its complex spectrum near the carrier is
``(A/2) e^(i phi) W(f - f_c)``, with ``W`` the windowed spectrum (DTFT) of ``m`` normalised
to ``W(0) = 1``: the carrier's own window leakage and the skirt of the load's slow variation
(ramp, gust, turbulence) in one function. On a 60 s record of ``srikanth2016`` this
reproduces the complex spectrum around the 653.04 Hz line to 0.1-0.2 % of each bin over
+-0.3 Hz (the skirt is 40-65 dB under the carrier).

The load channel (:meth:`ModulationSpectrum.from_record`) is any the record has: an
internal (mesh) torque, else a torque or power channel (SCADA generator torque or power),
else a speed channel -- the one whose mean stands out most from its fluctuation.

:func:`explain_skirts` tests the peaks identify left unexplained:

1. *skirt*: the explained carriers of the channel within :data:`SKIRT_REACH_HZ` of the peak
   get complex amplitudes by least squares on their own bins; if their skirts reproduce the
   record's complex spectrum at the peak's bin and its two neighbours (each residual at
   least :data:`SKIRT_RESIDUAL_DB` under the bin), the peak is a skirt peak
   (``match = <carrier>+load.skirt`` or ``-``, kind ``load``);
2. *slow load*: a peak between the main lobe of 0 Hz and :data:`SKIRT_REACH_HZ` is the
   load's own slow variation when ``a W + b K`` (``K`` the window's spectrum, from the
   removed mean), fitted once over that whole band of the channel, reproduces its three
   bins (``match = load.variation``).

All compare complex spectra bin by bin (amplitude, phase and shape), not frequencies alone.
Confidence of a skirt match: the carrier's confidence times ``1 - r`` (``r`` the largest
residual ratio of the three bins, at most 0.32); of the slow load: ``1 - r``, times the
peak's strength ``1 - 0.5 min_snr / snr``. Controls (60 s record): with W's frequency axis
scaled by 0.73-1.37 the rule explains 0 skirt peaks instead of 96; of 29 tones injected in
skirts, 0 were taken for skirt peaks.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import scipy.fft
import scipy.signal

from cmtools.analysis._windows import window_info, window_values
__all__ = ["ModulationSpectrum", "explain_skirts", "is_skirt", "SKIRT_RESIDUAL_DB",
           "SKIRT_REACH_HZ"]

#: a skirt (or a skirt plus one line) explains a bin when the residual is this far under it, dB
SKIRT_RESIDUAL_DB = 10.0
#: farthest offset from a carrier looked at, Hz
SKIRT_REACH_HZ = 2.0
#: samples of W per resolution bin of the record (linear interpolation of the centred W)
_OVERSAMPLE = 32
#: a peak closer to a carrier than this (bins: the Hann main-lobe half-width) is the carrier
_MAIN_LOBE_BINS = 2.0


class ModulationSpectrum:
    """``W(nu)`` of a torque channel: the spectral shape every mesh line of the record has.

    Parameters
    ----------
    torque : numpy.ndarray
        Transmitted torque over the whole record (any unit: it is normalised by its mean).
    fs_hz : float
        Sample rate, Hz.
    window : str
        The record spectrum's window (``"hann"``).
    channel : str
        Name of the torque channel (reported in the notes).
    reach_hz : float
        Offsets evaluated, ``-reach_hz .. reach_hz``.
    """

    def __init__(self, torque, fs_hz: float, *, window: str = "hann", channel: str = "",
                 reach_hz: float = SKIRT_REACH_HZ):
        x = np.asarray(torque, dtype=float)
        self.n = n = x.size
        self.fs_hz = float(fs_hz)
        w = window_values(window_info(window, n))
        m = w * (x / np.mean(x))
        self.step_hz = fs_hz / n / _OVERSAMPLE
        npts = int(np.ceil(reach_hz / self.step_hz)) + 2
        nu = np.arange(npts) * self.step_hz
        # centred (the window's linear phase removed), so they vary slowly between samples
        shift = np.exp(1j * np.pi * nu * (n - 1) / fs_hz)
        band = [0.0, npts * self.step_hz]
        self._centred = scipy.signal.zoom_fft(m, band, m=npts, fs=fs_hz) / np.sum(m) * shift
        self._window = scipy.signal.zoom_fft(w, band, m=npts, fs=fs_hz) / np.sum(w) * shift
        self.reach_hz = float(reach_hz)
        self.channel = channel

    @classmethod
    def from_record(cls, record, *, window: str = "hann"):
        """From the record's load: of its internal-torque channels, else its torque or power
        channels, else its speed channels, the one whose mean stands out most from its
        fluctuation; None without one, or when no mean exceeds one standard deviation (the
        normalisation ``W(0) = 1`` would be ill-conditioned)."""
        groups = ([c for c in record.channels if c.name.endswith("/internal_torque")
                   or c.quantity == "internal_torque"],
                  [c for c in record.channels if c.quantity in ("torque", "power")],
                  [c for c in record.channels if c.quantity == "speed"])
        for chans in groups:
            best, name = 1.0, None
            for c in chans:
                x = np.asarray(c.data, dtype=float)
                sd = float(np.std(x))
                if x.size >= 16 and np.all(np.isfinite(x)) and sd > 0 and abs(np.mean(x)) / sd > best:
                    best, name = abs(float(np.mean(x))) / sd, c.name
            if name is not None:
                return cls(record.channel(name).data, record.fs_hz, window=window, channel=name)
        return None

    def __call__(self, offset_hz):
        """Complex ``W`` at the offsets (Hz, either sign); 0 beyond the reach."""
        return self._at(self._centred, offset_hz)

    def window_kernel(self, offset_hz):
        """The window's own normalised spectrum ``K`` (a steady line's shape) at the offsets."""
        return self._at(self._window, offset_hz)

    def _at(self, centred, offset_hz):
        nu = np.asarray(offset_hz, dtype=float)
        q = np.abs(nu) / self.step_hz
        grid = np.arange(centred.size)
        c = (np.interp(q, grid, centred.real, right=0.0)
             + 1j * np.interp(q, grid, centred.imag, right=0.0))
        c = np.where(nu < 0, np.conj(c), c)
        return c * np.exp(-1j * np.pi * nu * (self.n - 1) / self.fs_hz)


def _complex_spectrum(x, n_fft: int, window: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    w = window_values(window_info(window, x.size))
    return scipy.fft.rfft(w * (x - np.mean(x)), n_fft)


def explain_skirts(table: pd.DataFrame, data, spectrum, modulation: ModulationSpectrum, *,
                   window: str = "hann", min_snr: float = 6.0,
                   reporting_threshold: float = 0.5) -> int:
    """Name the unexplained peaks of identify's table that are skirts of explained carriers
    or the load's slow variation (module notes), in place; returns how many.

    Parameters
    ----------
    table : pandas.DataFrame
        identify's peaks table of the channel.
    data : numpy.ndarray
        The channel's samples (the whole record the spectrum was taken of).
    spectrum : cmtools.analysis.Spectrum
        The channel's spectrum (its bins: resolution and length).
    modulation : ModulationSpectrum
        The record's load modulation.
    window : str
        The spectrum's window.
    """
    df = float(spectrum.bin_width_hz)
    f_bins = np.asarray(spectrum.frequency_hz, dtype=float)
    ex = table["explained"].astype(bool)
    carriers = table[ex & (table["kind"] != "load")]
    todo = table.index[~ex]
    if not len(todo) or f_bins.size < 5 or df <= 0:
        return 0
    X = _complex_spectrum(data, int(spectrum.nfft), window)[:f_bins.size]
    f_c = carriers["frequency_hz"].to_numpy(float)
    a_c = carriers["amplitude"].to_numpy(float)
    c_c = carriers["confidence"].to_numpy(float)
    names_c = carriers["match"].astype(str).to_numpy()
    limit = 10 ** (-SKIRT_RESIDUAL_DB / 20)

    def bins(f, half):
        k = int(np.rint((f - f_bins[0]) / df))
        return np.arange(max(k - half, 0), min(k + half, f_bins.size - 1) + 1)

    # the channel's own slow part, if it follows the load: a W + b K (K: the window's
    # spectrum, from the removed mean) fitted over the whole 0 .. reach band beyond 0's main lobe
    band = np.arange(int(np.ceil(_MAIN_LOBE_BINS)) + 1,
                     min(int(modulation.reach_hz / df), f_bins.size - 1))

    def slow_basis(k):
        return np.stack([modulation(f_bins[k]), modulation.window_kernel(f_bins[k])], axis=1)

    ab = np.linalg.lstsq(slow_basis(band), X[band], rcond=None)[0] if band.size >= 8 else None
    n = 0
    for i in todo:
        f, a = float(table.at[i, "frequency_hz"]), float(table.at[i, "amplitude"])
        strength = max(0.0, 1.0 - 0.5 * min_snr / max(float(table.at[i, "snr"]), 1e-12))
        if ab is not None and band[0] * df <= f <= band[-1] * df:
            kp = bins(f, 1)
            mag = np.maximum(np.abs(X[kp]), 1e-300)
            err = float(np.max(np.abs(X[kp] - slow_basis(kp) @ ab) / mag))
            if err <= limit:
                _mark(table, i, "load.variation", float(f_bins[kp][1]), 0.5 * df,
                      (1.0 - err) * strength, reporting_threshold, f)
                n += 1
                continue
        near = np.flatnonzero((np.abs(f_c - f) <= modulation.reach_hz) & (a_c > a)
                              & (np.abs(f_c - f) > _MAIN_LOBE_BINS * df))
        near = near[np.argsort(np.abs(f_c[near] - f))][:8]
        if not near.size:
            continue
        # carrier amplitudes: least squares on the carriers' own bins, jointly
        rows = np.unique(np.concatenate([bins(f_c[k], 1) for k in near]))
        G = np.stack([modulation(f_bins[rows] - f_c[k]) for k in near], axis=1)
        amp = np.linalg.lstsq(G, X[rows], rcond=None)[0]
        kp = bins(f, 1)
        S = np.stack([modulation(f_bins[kp] - f_c[k]) for k in near], axis=1) @ amp
        mag = np.maximum(np.abs(X[kp]), 1e-300)
        err = float(np.max(np.abs(X[kp] - S) / mag))
        if err > limit:
            continue
        main = near[int(np.argmax(np.abs(amp * modulation(f - f_c[near]))))]
        sign = "+" if f > f_c[main] else "-"
        _mark(table, i, f"{names_c[main]}{sign}load.skirt", float(f_bins[kp][len(kp) // 2]),
              0.5 * df, c_c[main] * (1.0 - err) * strength, reporting_threshold, f)
        n += 1
    return n


def is_skirt(names: pd.Series) -> pd.Series:
    """Rows matched by this module (a skirt or the slow load is not a carrier)."""
    n = names.fillna("").astype(str)
    return n.str.endswith("load.skirt") | (n == "load.variation")


_MARKED = ("match", "kind", "harmonic", "line_frequency_hz", "error_hz", "tolerance_hz",
           "confidence", "explained", "family", "p_coincidence", "family_support")


def _mark(table, i, name, f_match, tol, confidence, threshold, f):
    # one scalar set per cell (``.at``): a row-and-column-list ``.loc`` set cost ~6 ms a row
    for col, value in zip(_MARKED, (name, "load", 1, f_match, f - f_match, tol, confidence,
                                    confidence >= threshold, "load", np.nan, 0)):
        table.at[i, col] = value
