"""Spectrogram (short-time amplitude spectra) and cepstrum."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from cmtools.errors import field_error

from ._checks import as_fs, as_signal
from ._plot import axes, unit_label
from ._windows import window_info, window_values

__all__ = ["Spectrogram", "Cepstrum", "spectrogram", "cepstrum"]


@dataclass(eq=False)
class Spectrogram:
    """Short-time amplitude spectra.

    Attributes
    ----------
    time_s : ndarray
        Centre time of each frame, s (from the record start).
    frequency_hz : ndarray
        Bin frequencies, Hz.
    amplitude : ndarray
        ``(n_frames, n_bins)`` peak amplitude in ``unit`` (coherent gain divided out).
    resolution_hz : float
        ``fs / nperseg``, Hz.
    """

    time_s: np.ndarray
    frequency_hz: np.ndarray
    amplitude: np.ndarray
    unit: str = ""
    quantity: str = ""
    window: str = "hann"
    fs_hz: float = 1.0
    nperseg: int = 0
    resolution_hz: float = 0.0

    def to_frame(self):
        """Long-format ``pandas.DataFrame``: ``time_s, frequency_hz, amplitude``."""
        import pandas as pd

        t, f = np.meshgrid(self.time_s, self.frequency_hz, indexing="ij")
        return pd.DataFrame({"time_s": t.ravel(), "frequency_hz": f.ravel(),
                             "amplitude": self.amplitude.ravel()})

    def plot(self, ax=None, *, db: bool = True, fmax_hz: float | None = None):
        """Colour map of amplitude (dB re 1 ``unit`` by default) over time and frequency."""
        ax = axes(ax)
        a = self.amplitude
        m = slice(None) if fmax_hz is None else self.frequency_hz <= fmax_hz
        z = 20 * np.log10(np.maximum(a[:, m], 1e-300)) if db else a[:, m]
        mesh = ax.pcolormesh(self.time_s, self.frequency_hz[m], z.T, shading="nearest")
        cb = ax.figure.colorbar(mesh, ax=ax)
        cb.set_label(("amplitude [dB re 1 %s]" % self.unit) if db else unit_label("amplitude", self.unit))
        ax.set_xlabel("time [s]")
        ax.set_ylabel("frequency [Hz]")
        return ax


def spectrogram(x, fs, *, nperseg: int = 1024, overlap: float = 0.5, window: str = "hann",
                nfft: int | None = None, unit: str = "", quantity: str = "",
                batch: int = 256) -> Spectrogram:
    """Short-time amplitude spectra of a record.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    nperseg : int
        Frame length, samples (resolution ``fs/nperseg`` Hz, time step
        ``(1 - overlap) nperseg / fs`` s).
    overlap : float
        Overlap fraction of frames, 0 <= overlap < 1.
    window : str
        Window (coherent gain divided out: a steady tone of amplitude A reads about A).
    nfft : int, optional
        Transform length per frame (zero padding), >= nperseg.

    Returns
    -------
    Spectrogram
    """
    x = as_signal(x)
    fs = as_fs(fs)
    n = len(x)
    nperseg = int(nperseg)
    if not 4 <= nperseg <= n:
        raise field_error("nperseg", f"must be between 4 and the record length {n}", nperseg)
    if not 0 <= overlap < 1:
        raise field_error("overlap", "must be a fraction in [0, 1)", overlap)
    nfft = nperseg if nfft is None else int(nfft)
    if nfft < nperseg:
        raise field_error("nfft", f"must be at least nperseg = {nperseg}", nfft)
    step = max(1, nperseg - int(np.floor(overlap * nperseg)))
    info = window_info(window, nperseg)
    w = window_values(info).astype(x.dtype, copy=False)
    segs = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::step]
    nseg = segs.shape[0]
    out = np.empty((nseg, nfft // 2 + 1), dtype=np.float64)
    for b in range(0, nseg, batch):
        s = segs[b:b + batch]
        s = (s - s.mean(axis=1, keepdims=True)) * w
        out[b:b + batch] = np.abs(scipy.fft.rfft(s, nfft, axis=1))
    out *= 2.0 / info.s1
    out[:, 0] /= 2.0
    if nfft % 2 == 0:
        out[:, -1] /= 2.0
    t = (np.arange(nseg) * step + nperseg / 2) / fs
    f = np.arange(nfft // 2 + 1) * fs / nfft
    return Spectrogram(t, f, out, unit, quantity, info.name, fs, nperseg, fs / nperseg)


@dataclass(eq=False)
class Cepstrum:
    """Real power cepstrum ``irfft(log |X|^2)``.

    Attributes
    ----------
    quefrency_s : ndarray
        Quefrency, s; a family of harmonics spaced ``df`` Hz gives rahmonics at ``k/df`` s.
    cepstrum : ndarray
        Cepstral coefficients (dimensionless, natural-log power).
    """

    quefrency_s: np.ndarray
    cepstrum: np.ndarray
    fs_hz: float = 1.0

    def to_frame(self):
        """``pandas.DataFrame`` with ``quefrency_s``, ``cepstrum``."""
        import pandas as pd

        return pd.DataFrame({"quefrency_s": self.quefrency_s, "cepstrum": self.cepstrum})

    def plot(self, ax=None, *, min_quefrency_s: float | None = None, max_quefrency_s: float | None = None):
        """Plot the cepstrum against quefrency (first half; DC region clipped)."""
        ax = axes(ax)
        q, c = self.quefrency_s, self.cepstrum
        lo = 5 / self.fs_hz if min_quefrency_s is None else min_quefrency_s
        hi = q[-1] if max_quefrency_s is None else max_quefrency_s
        m = (q >= lo) & (q <= hi)
        ax.plot(q[m], c[m], lw=0.8, label="power cepstrum")
        ax.set_xlabel("quefrency [s]")
        ax.set_ylabel("cepstrum [-]")
        ax.legend(loc="upper right")
        return ax


def cepstrum(x, fs, *, window: str = "hann") -> Cepstrum:
    """Real power cepstrum of a record (detects harmonic and sideband families).

    Parameters
    ----------
    x : array_like
        Samples (any unit; the cepstrum is dimensionless).
    fs : float
        Sample rate, Hz.
    window : str
        Window applied before the FFT.

    Returns
    -------
    Cepstrum
        Quefrencies 0 .. n/(2 fs) s.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    n = len(x)
    nfft = scipy.fft.next_fast_len(n, real=True)
    info = window_info(window, n)
    w = window_values(info)
    spec = scipy.fft.rfft((x - x.mean()) * w, nfft)
    power = spec.real ** 2 + spec.imag ** 2
    floor = np.max(power) * 1e-20
    c = scipy.fft.irfft(np.log(power + floor), nfft)[: nfft // 2]
    return Cepstrum(np.arange(len(c)) / fs, c, fs)
