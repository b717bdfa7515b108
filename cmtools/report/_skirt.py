"""Load-modulation skirts of mesh lines (private).

A mesh force carries the torque it transmits, so every mesh line ``A cos(2 pi f_c t + phi)``
of a record is amplitude-modulated by ``m(t) = T(t) / mean(T)``. Windowed over the record,
its complex spectrum near the carrier is ``(A/2) e^(i phi) W(f - f_c)``, with ``W`` the
windowed spectrum (DTFT) of ``m`` normalised to ``W(0) = 1``: the carrier's own window
leakage and the skirt of the torque's slow variation (ramp, gust, turbulence) in one
function. On a 60 s record of ``srikanth2016`` this reproduces the complex spectrum around
the 653.04 Hz line to 0.1-0.2 % of each bin over +-0.3 Hz (the skirt is 40-65 dB under the
carrier).

:func:`explain_skirts` uses it on the peaks nothing else explains, and on broad peaks that
only their width made natural-frequency candidates (a 30 s record gives each mesh line broad
shoulders at +-0.14 Hz, which had passed for 542 lightly damped modes over a report):

1. *skirt*: the explained carriers of the channel within :data:`SKIRT_REACH_HZ` of the peak
   get complex amplitudes by least squares on their own bins; if their skirts reproduce the
   record's complex spectrum at the peak's bin and its two neighbours (each residual at
   least :data:`SKIRT_RESIDUAL_DB` under the bin), the peak is a skirt peak;
2. *line in a skirt*: otherwise, a ground-truth line within the main lobe (2 bins) of the
   peak, itself modulated (amplitude fitted to the residual of step 1 on five bins), must
   leave the same small residual. The skirt a line sits in moves its peak: half a bin in
   a 60 s record, 1.5 bins next to the broad shoulders of a 30 s one (301.468 Hz for the
   301.418 Hz line), beyond the ground truth's plain frequency tolerance; the five-bin fit
   at the line's own frequency is the test (the neighbouring line 301.516 Hz leaves -6 dB).

3. *slow load*: a peak between the main lobe of 0 Hz and :data:`SKIRT_REACH_HZ` is the
   transmitted torque's own slow variation when ``a W + b K`` (``K`` the window's spectrum,
   from the removed mean), fitted once over that whole band of the channel, reproduces its
   three bins: torque channels carry ``T(t)`` itself.

All compare complex spectra bin by bin (amplitude, phase and shape), not frequencies alone.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import scipy.fft
import scipy.signal

from cmtools.analysis._windows import window_info, window_values
from cmtools.report._identify import add_note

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
        """From the record's transmitted torque: of its ``*/internal_torque`` channels (mesh
        force times radius, which the simulator writes) the one whose mean stands out most
        from its fluctuation; None without one, or when no mean exceeds one standard
        deviation (the normalisation ``W(0) = 1`` would be ill-conditioned)."""
        best, name = 1.0, None
        for c in record.names:
            if not c.endswith("/internal_torque"):
                continue
            x = np.asarray(record.channel(c).data, dtype=float)
            sd = float(np.std(x))
            if x.size >= 16 and np.all(np.isfinite(x)) and sd > 0 and abs(np.mean(x)) / sd > best:
                best, name = abs(float(np.mean(x))) / sd, c
        if name is None:
            return None
        return cls(record.channel(name).data, record.fs_hz, window=window, channel=name)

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


def explain_skirts(out: pd.DataFrame, data, spectrum, modulation: ModulationSpectrum, *,
                   window: str = "hann", lines: pd.DataFrame | None = None) -> None:
    """Mark peaks of one channel that are explained carriers' skirts as matched, in place.

    Candidates: unexplained peaks and broad peaks that are natural-frequency candidates by
    their width alone (no natural frequency near them).

    Parameters
    ----------
    out : pandas.DataFrame
        The channel's identified-frequency table.
    data : numpy.ndarray
        The channel's samples (the whole record the spectrum was taken of).
    spectrum : cmtools.analysis.Spectrum
        The channel's spectrum (its bins: resolution and length).
    modulation : ModulationSpectrum
        The record's torque modulation.
    window : str
        The spectrum's window.
    lines : pandas.DataFrame, optional
        Known (ground-truth) lines for step 2 (see the module notes): ``name``, ``kind``,
        ``frequency_hz``.
    """
    df = float(spectrum.bin_width_hz)
    f_bins = np.asarray(spectrum.frequency_hz, dtype=float)
    carriers = out[(out["category"] == "matched") & out["amplitude"].notna()
                   & ~is_skirt(out["match_name"])]
    # unexplained peaks, and broad peaks taken for modes only by their width (no natural
    # frequency near): a strong line's skirt is broad too
    broad = (out["category"] == "natural_candidate") & out["natural_frequency_hz"].isna()
    todo = out.index[((out["category"] == "unexplained") | broad) & (out["source"] == "peak")
                     & out["ground_truth_name"].isna() & out["amplitude"].notna()]
    if not len(todo) or f_bins.size < 5 or df <= 0:
        return
    X = _complex_spectrum(data, int(spectrum.nfft), window)[:f_bins.size]
    f_c = carriers["frequency_hz"].to_numpy(float)
    a_c = carriers["amplitude"].to_numpy(float)
    names_c = carriers["match_name"].astype(str).to_numpy()
    f_l = lines["frequency_hz"].to_numpy(float) if lines is not None else np.zeros(0)
    limit = 10 ** (-SKIRT_RESIDUAL_DB / 20)

    def bins(f, half):
        k = int(np.rint((f - f_bins[0]) / df))
        return np.arange(max(k - half, 0), min(k + half, f_bins.size - 1) + 1)

    # the channel's own slow part, if it follows the torque: a W + b K (K: the window's
    # spectrum, from the removed mean) fitted over the whole 0 .. reach band beyond 0's main lobe
    band = np.arange(int(np.ceil(_MAIN_LOBE_BINS)) + 1,
                     min(int(modulation.reach_hz / df), f_bins.size - 1))

    def slow_basis(k):
        return np.stack([modulation(f_bins[k]), modulation.window_kernel(f_bins[k])], axis=1)

    ab = np.linalg.lstsq(slow_basis(band), X[band], rcond=None)[0] if band.size >= 8 else None

    for i in todo:
        f, a = float(out.at[i, "frequency_hz"]), float(out.at[i, "amplitude"])
        if ab is not None and band[0] * df <= f <= band[-1] * df:
            kp = bins(f, 1)
            mag = np.maximum(np.abs(X[kp]), 1e-300)
            err = float(np.max(np.abs(X[kp] - slow_basis(kp) @ ab) / mag))
            if err <= limit:
                _mark(out, i, "load.variation", "load", float(f_bins[kp][1]), 0.5 * df,
                      f"slow variation of the transmitted torque: the spectrum of "
                      f"{modulation.channel} / its mean, scaled to this channel over 0-"
                      f"{modulation.reach_hz:g} Hz, reproduces the 3 bins to "
                      f"{20 * np.log10(err):.0f} dB", f)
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
        kp = bins(f, 2)
        S = np.stack([modulation(f_bins[kp] - f_c[k]) for k in near], axis=1) @ amp
        R = X[kp] - S
        mag = np.maximum(np.abs(X[kp]), 1e-300)
        inner = slice(1, 4) if kp.size == 5 else slice(0, kp.size)
        j_main = int(np.argmax(np.abs(amp * modulation(f - f_c[near]))))
        main = near[j_main]
        how, err = None, float(np.max(np.abs(R[inner]) / mag[inner]))
        if err <= limit:
            how = "skirt"
        else:
            for j in np.flatnonzero(np.abs(f_l - f) <= _MAIN_LOBE_BINS * df):
                g = modulation(f_bins[kp] - f_l[j])
                b = np.vdot(g, R) / np.vdot(g, g)
                e = float(np.max(np.abs(R - b * g) / mag))
                if e <= limit and (how is None or e < err):
                    how, err, line = "line", e, lines.iloc[j]
        if how is None:
            continue
        sign = "+" if f > f_c[main] else "-"
        rel_db = 20 * np.log10(np.abs(X[kp][len(kp) // 2]) / max(abs(amp[j_main]), 1e-300))
        if how == "skirt":
            name, kind = f"{names_c[main]}{sign}load.skirt", "sideband"
            f_match, tol = float(f_bins[kp][len(kp) // 2]), 0.5 * df
            note = (f"modulation skirt of {names_c[main]} ({f_c[main]:.4f} Hz, offset "
                    f"{f - f_c[main]:+.4f} Hz, {rel_db:.1f} dB re the carrier): the skirts of "
                    f"{near.size} explained line(s) reproduce the 3 bins to "
                    f"{20 * np.log10(err):.0f} dB")
        else:
            name, kind = str(line["name"]), str(line["kind"])
            f_match, tol = float(line["frequency_hz"]), _MAIN_LOBE_BINS * df
            note = (f"ground-truth line at {f_match:.4f} Hz in the modulation skirt of "
                    f"{names_c[main]} ({f_c[main]:.4f} Hz): skirts plus that line reproduce the "
                    f"5 bins to {20 * np.log10(err):.0f} dB")
        _mark(out, i, name, kind, f_match, tol, note, f)


def is_skirt(names: pd.Series) -> pd.Series:
    """Rows this module matched (a skirt or the slow load is not a carrier)."""
    n = names.fillna("").astype(str)
    return n.str.endswith("load.skirt") | (n == "load.variation")


def _mark(out, i, name, kind, f_match, tol, note, f):
    out.loc[i, ["category", "match_name", "match_kind", "match_harmonic",
                "match_frequency_hz", "error_hz", "tolerance_hz", "match_confidence",
                "ground_truth_name", "damping_ratio"]] = [
        "matched", name, kind, None, f_match, f - f_match, tol, None, name, None]
    add_note(out, i, note)
