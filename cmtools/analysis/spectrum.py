"""Amplitude, RMS and power spectra of a sampled signal, and zoom on a band.

Scaling conventions (one-sided, Hz):

- ``amplitude`` ("peak"): a tone ``A sin(2 pi f t)`` reads ``A`` at ``f``. The window's
  coherent gain is divided out for every window, so the reading is exact for a bin-centred
  tone; with ``window="flattop"`` it is within 0.1 % anywhere between bins.
- ``rms``: amplitude / sqrt(2) (the DC bin is not divided).
- ``psd`` (Welch): unit^2/Hz; integrating over frequency gives the mean square.

Any record length is transformed at fast-FFT speed: the windowed record is zero-padded to
``scipy.fft.next_fast_len`` (padding interpolates the spectrum; the resolution stays
``fs / n``). float32 input is transformed in float32 (half the memory, twice the speed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft
import scipy.signal

from cmtools.errors import field_error

from ._checks import as_band, as_fs, as_signal
from ._fft import rfft_abs
from ._plot import axes, unit_label
from ._windows import apply_window, window_info, window_values

__all__ = ["Spectrum", "amplitude_spectrum", "rms_spectrum", "psd", "zoom_spectrum"]

_SCALINGS = ("amplitude", "rms", "psd")


@dataclass(eq=False)
class Spectrum:
    """A one-sided spectrum.

    Attributes
    ----------
    frequency_hz : ndarray
        Frequencies of the bins, Hz.
    values : ndarray
        Amplitude (peak, ``scaling="amplitude"``), RMS (``"rms"``), in ``unit``; or power
        spectral density in ``unit^2/Hz`` (``"psd"``).
    scaling : str
        ``"amplitude"``, ``"rms"`` or ``"psd"``.
    unit, quantity : str
        Unit and quantity of the signal (e.g. ``"m/s^2"``, ``"acceleration"``).
    window : str
        Window used.
    fs_hz : float
        Sample rate of the signal, Hz.
    n_samples : int
        Samples per transform (record or segment length).
    nfft : int
        Transform length after zero padding.
    resolution_hz : float
        Frequency resolution ``fs / n_samples``, Hz (padding does not improve it).
    bin_width_hz : float
        Grid spacing ``fs / nfft``, Hz.
    enbw_hz : float
        Equivalent noise bandwidth of the window, Hz.
    n_averages : int
        Segments averaged (Welch), 1 for a single transform.
    """

    frequency_hz: np.ndarray
    values: np.ndarray
    scaling: str
    unit: str = ""
    quantity: str = ""
    window: str = "rect"
    fs_hz: float = 1.0
    n_samples: int = 0
    nfft: int = 0
    resolution_hz: float = 0.0
    bin_width_hz: float = 0.0
    enbw_hz: float = 0.0
    n_averages: int = 1
    metadata: dict = field(default_factory=dict)

    @property
    def amplitude(self) -> np.ndarray:
        """Peak amplitude per bin in ``unit`` (amplitude or rms scaling only)."""
        if self.scaling == "amplitude":
            return self.values
        if self.scaling == "rms":
            a = self.values * np.sqrt(2.0)
            a[0] = self.values[0]
            return a
        raise field_error("scaling", "must be 'amplitude' or 'rms' for .amplitude", self.scaling)

    @property
    def value_unit(self) -> str:
        """Unit of :attr:`values` (``unit`` or ``unit^2/Hz``)."""
        if self.scaling == "psd":
            return f"({self.unit})^2/Hz" if self.unit else "1/Hz"
        return self.unit

    def mean_square(self, band_hz: tuple[float, float] | None = None) -> float:
        """Mean square of the signal in a band (Parseval), ``unit^2``.

        Parameters
        ----------
        band_hz : (float, float), optional
            Band ``(low, high)`` in Hz, inclusive; whole spectrum when omitted.
        """
        f, v = self.frequency_hz, self.values
        m = slice(None) if band_hz is None else (f >= band_hz[0]) & (f <= band_hz[1])
        if self.scaling == "psd":
            return float(np.sum(v[m]) * self.bin_width_hz)
        a2 = np.square(self.amplitude.astype(np.float64)) / 2.0
        a2[0] *= 2.0
        if self.nfft % 2 == 0 and len(a2) == self.nfft // 2 + 1:
            a2[-1] *= 2.0
        return float(np.sum(a2[m]) * self.bin_width_hz / self.enbw_hz)

    def rms(self, band_hz: tuple[float, float] | None = None) -> float:
        """RMS of the signal in a band (see :meth:`mean_square`), ``unit``."""
        return float(np.sqrt(self.mean_square(band_hz)))

    def value_at(self, frequency_hz: float) -> float:
        """Value of the bin nearest ``frequency_hz`` (Hz)."""
        i = int(np.argmin(np.abs(self.frequency_hz - frequency_hz)))
        return float(self.values[i])

    def to_frame(self):
        """``pandas.DataFrame`` with columns ``frequency_hz`` and the scaling name."""
        import pandas as pd

        return pd.DataFrame({"frequency_hz": self.frequency_hz, self.scaling: self.values})

    def plot(self, ax=None, *, log: bool | None = None, max_points: int = 200_000, **kwargs):
        """Plot the spectrum; returns the Axes. Long spectra are reduced by block maxima."""
        ax = axes(ax)
        f, v = _decimate_for_plot(self.frequency_hz, self.values, max_points)
        label = kwargs.pop("label", f"{self.scaling}, {self.window} window, "
                                    f"df = {self.resolution_hz:.4g} Hz")
        ax.plot(f, v, label=label, lw=0.8, **kwargs)
        if log if log is not None else self.scaling == "psd":
            ax.set_yscale("log")
        name = {"amplitude": "amplitude (peak)", "rms": "amplitude (RMS)", "psd": "PSD"}[self.scaling]
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(unit_label(f"{self.quantity + ' ' if self.quantity else ''}{name}",
                                 self.value_unit))
        ax.legend(loc="upper right")
        return ax


def _decimate_for_plot(f, v, max_points):
    if len(v) <= max_points:
        return f, v
    k = int(np.ceil(len(v) / max_points))
    n = len(v) // k * k
    idx = np.argmax(v[:n].reshape(-1, k), axis=1) + np.arange(0, n, k)
    return f[idx], v[idx]


def _fast_nfft(n: int, nfft) -> int:
    if nfft is None:  # even, with a fast half length (see _fft.rfft_abs)
        return 2 * scipy.fft.next_fast_len(-(-n // 2))
    nfft = int(nfft)
    if nfft < n:
        raise field_error("nfft", f"must be at least the record length {n}", nfft)
    return nfft


def amplitude_spectrum(x, fs, *, window: str = "flattop", nfft: int | None = None,
                       scaling: str = "amplitude", detrend: str | None = "mean",
                       unit: str = "", quantity: str = "") -> Spectrum:
    """Single-sided amplitude (or RMS) spectrum of a whole record.

    Parameters
    ----------
    x : array_like
        Samples, 1-D, finite, in ``unit``.
    fs : float
        Sample rate, Hz.
    window : str
        Window name (``"flattop"`` for amplitude accuracy, ``"hann"`` for resolution,
        ``"rect"``, ``"hamming"``, ``"blackman"``, ``"blackmanharris"`` or any
        ``scipy.signal.get_window`` name). Its coherent gain is divided out.
    nfft : int, optional
        Transform length (>= ``len(x)``); default the next fast length.
    scaling : {"amplitude", "rms"}
        Peak amplitude per bin, or RMS (amplitude / sqrt 2).
    detrend : {"mean", None}
        Subtract the mean before windowing (default) or not.
    unit, quantity : str
        Unit and quantity of ``x``, carried to the result for labels.

    Returns
    -------
    Spectrum
        ``frequency_hz`` from 0 to fs/2 Hz, amplitude in ``unit``.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    if scaling not in ("amplitude", "rms"):
        raise field_error("scaling", "must be 'amplitude' or 'rms'", scaling)
    if detrend not in ("mean", None):
        raise field_error("detrend", "must be 'mean' or None", detrend)
    n = len(x)
    nfft = _fast_nfft(n, nfft)
    info = window_info(window, n)
    buf = np.zeros(nfft, dtype=x.dtype)
    mean = float(np.mean(x, dtype=np.float64)) if detrend == "mean" else 0.0
    apply_window(x, info, buf, subtract=mean)
    amp = rfft_abs(buf)  # |rfft|, reusing buf's memory (buf is destroyed)
    del buf
    nbin = len(amp)
    amp *= 2.0 / info.s1
    amp[0] /= 2.0
    if nfft % 2 == 0:
        amp[-1] /= 2.0
    if scaling == "rms":
        end = nbin - 1 if nfft % 2 == 0 else nbin
        amp[1:end] /= np.sqrt(2.0)
    freq = np.arange(nbin, dtype=np.float64)
    freq *= fs / nfft
    return Spectrum(freq, amp, scaling, unit, quantity, info.name, fs, n, nfft, fs / n, fs / nfft,
                    info.enbw_bins * fs / n)


def rms_spectrum(x, fs, **kwargs) -> Spectrum:
    """RMS spectrum: :func:`amplitude_spectrum` with ``scaling="rms"`` (a tone of
    amplitude A reads A/sqrt(2)). Same parameters; ``unit`` RMS."""
    return amplitude_spectrum(x, fs, scaling="rms", **kwargs)


def _segments(x: np.ndarray, nperseg: int, step: int):
    return np.lib.stride_tricks.sliding_window_view(x, nperseg)[::step]


def psd(x, fs, *, nperseg: int | None = None, overlap: float = 0.5, window: str = "hann",
        detrend: str | None = "mean", unit: str = "", quantity: str = "",
        batch: int = 64) -> Spectrum:
    """Power spectral density by Welch's method (mean of modified periodograms).

    Equals ``scipy.signal.welch(..., detrend="constant", scaling="density")`` but works in
    batches of ``batch`` segments (at most about 4 M samples), so the memory rise stays small.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    nperseg : int, optional
        Segment length, samples; default a power of two near ``len(x)/8`` (>= 256 or the
        record). The resolution is ``fs / nperseg`` Hz.
    overlap : float
        Overlap fraction of consecutive segments, 0 <= overlap < 1.
    window : str
        Window name (default ``"hann"``).
    detrend : {"mean", None}
        Subtract each segment's mean.
    unit, quantity : str
        Unit and quantity of ``x``; the PSD is in ``unit^2/Hz``.

    Returns
    -------
    Spectrum
        ``scaling="psd"``, values in ``unit^2/Hz``.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    n = len(x)
    if nperseg is None:
        nperseg = min(n, max(256, 1 << int(np.log2(max(n / 8, 1)))))
    nperseg = int(nperseg)
    if not 2 <= nperseg <= n:
        raise field_error("nperseg", f"must be between 2 and the record length {n}", nperseg)
    if not 0 <= overlap < 1:
        raise field_error("overlap", "must be a fraction in [0, 1)", overlap)
    step = max(1, nperseg - int(np.floor(overlap * nperseg)))
    info = window_info(window, nperseg)
    w = window_values(info).astype(x.dtype, copy=False)
    segs = _segments(x, nperseg, step)
    nseg = segs.shape[0]
    acc = np.zeros(nperseg // 2 + 1)
    batch = max(1, min(batch, (1 << 22) // nperseg))  # at most ~4 M samples per batch
    for b in range(0, nseg, batch):
        s = segs[b:b + batch]
        s = s - s.mean(axis=1, keepdims=True) if detrend == "mean" else s.copy()
        s *= w
        spec = scipy.fft.rfft(s, axis=1, overwrite_x=True)
        acc += np.sum(spec.real ** 2 + spec.imag ** 2, axis=0)
    p = acc / (nseg * fs * info.s2)
    end = len(p) - 1 if nperseg % 2 == 0 else len(p)
    p[1:end] *= 2.0
    freq = np.arange(len(p)) * (fs / nperseg)
    return Spectrum(freq, p, "psd", unit, quantity, info.name, fs, nperseg, nperseg,
                    fs / nperseg, fs / nperseg, info.enbw_bins * fs / nperseg, nseg)


def zoom_spectrum(x, fs, band_hz: tuple[float, float], *, n_points: int | None = None,
                  window: str = "flattop", detrend: str | None = "mean", unit: str = "",
                  quantity: str = "") -> Spectrum:
    """Amplitude spectrum on a dense grid inside one band (zoom FFT, chirp z-transform).

    The grid is denser than ``fs/n`` when ``n_points`` asks for it, but the resolution is
    still ``fs / n`` Hz: zooming interpolates, it does not separate lines closer than the
    resolution.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    band_hz : (float, float)
        Band ``(low, high)``, Hz, inside 0..fs/2.
    n_points : int, optional
        Grid points in the band (default: 8 per resolution bin, at least 64).
    window : str
        Window (coherent gain divided out, as in :func:`amplitude_spectrum`).

    Returns
    -------
    Spectrum
        Amplitude (peak) in ``unit`` on ``n_points`` frequencies from low to high.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    lo, hi = as_band(band_hz, fs)
    n = len(x)
    if n_points is None:
        n_points = max(64, int(np.ceil(8 * (hi - lo) * n / fs)) + 1)
    n_points = int(n_points)
    if n_points < 2:
        raise field_error("n_points", "must be at least 2", n_points)
    info = window_info(window, n)
    buf = np.empty(n, dtype=np.float64)
    mean = float(np.mean(x, dtype=np.float64)) if detrend == "mean" else 0.0
    apply_window(x, info, buf, subtract=mean)
    zfft = scipy.signal.ZoomFFT(n, [lo, hi], m=n_points, fs=fs, endpoint=True)
    amp = np.abs(zfft(buf)) * (2.0 / info.s1)
    freq = np.linspace(lo, hi, n_points)
    amp[freq == 0] /= 2.0
    step = (hi - lo) / (n_points - 1)
    return Spectrum(freq, amp, "amplitude", unit, quantity, info.name, fs, n, int(round(fs / step)),
                    fs / n, step, info.enbw_bins * fs / n, metadata={"band_hz": (lo, hi)})
