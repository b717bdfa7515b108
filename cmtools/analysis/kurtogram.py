"""Fast kurtogram (spectral kurtosis over a 1/3-binary tree of bands, Antoni 2007).

J. Antoni, "Fast computation of the kurtogram for the detection of transient faults",
Mechanical Systems and Signal Processing 21 (2007) 108-124.

The band partition is Antoni's: level ``k`` splits 0..fs/2 into ``2^k`` bands, the
intermediate level ``k + log2(3) - 1`` (printed "k.6") into ``3 * 2^(k-1)`` bands. Each band's
complex envelope is obtained here by frequency-domain band-pass (one FFT of the record, one
short inverse FFT per band at a decimated rate) instead of Antoni's quasi-analytic FIR
cascade; the spectral kurtosis is ``E|c|^4 / (E|c|^2)^2 - 2`` (0 for Gaussian noise, large for
repetitive impacts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from cmtools.errors import field_error

from ._checks import as_fs, as_signal
from ._plot import axes

__all__ = ["Kurtogram", "fast_kurtogram", "band_envelope", "EMPTY_BAND_RATIO"]

#: fraction of the record cut from each end of a band's envelope before its kurtosis (the
#: frequency-domain band-pass wraps around: an untapered record's ends make filter
#: transients, kurtosis 94 where the record itself has -0.5)
END_TRIM = 0.05
#: Tukey taper (total tapered fraction) of the record the kurtogram analyses
TAPER = 0.1
#: a band whose mean power is below this fraction of the median band power of its level is
#: "empty" (e.g. above the anti-alias filter) and never chosen as the best band
EMPTY_BAND_RATIO = 1e-2


@dataclass(eq=False)
class Kurtogram:
    """Spectral kurtosis per band.

    Attributes
    ----------
    levels : ndarray
        Level of each row (0, 1, 1.585, 2, 2.585, ...).
    band_width_hz : ndarray
        Band width of each row, Hz.
    kurtosis : list of ndarray
        Per row, the spectral kurtosis of each band (dimensionless), from 0 Hz upwards.
    best_band_hz : (float, float)
        Band of maximum kurtosis, Hz.
    best_kurtosis : float
        Its spectral kurtosis.
    """

    levels: np.ndarray
    band_width_hz: np.ndarray
    kurtosis: list
    fs_hz: float
    best_band_hz: tuple
    best_kurtosis: float
    best_level: float

    def to_frame(self):
        """Long table: level, band_low_hz, band_high_hz, kurtosis."""
        import pandas as pd

        rows = []
        for lev, bw, ks in zip(self.levels, self.band_width_hz, self.kurtosis):
            for i, k in enumerate(ks):
                rows.append({"level": lev, "band_low_hz": i * bw, "band_high_hz": (i + 1) * bw,
                             "kurtosis": k})
        return pd.DataFrame(rows)

    def plot(self, ax=None):
        """Kurtogram map (frequency in Hz against level), best band marked."""
        ax = axes(ax)
        nrow = len(self.levels)
        res = max(len(k) for k in self.kurtosis) * 4
        img = np.zeros((nrow, res))
        for r, ks in enumerate(self.kurtosis):
            img[r] = ks[(np.arange(res) * len(ks)) // res]
        mesh = ax.imshow(img, aspect="auto", origin="upper", interpolation="nearest",
                         extent=(0, self.fs_hz / 2, nrow - 0.5, -0.5))
        ax.set_yticks(range(nrow), [f"{v:.1f}" for v in self.levels])
        cb = ax.figure.colorbar(mesh, ax=ax)
        cb.set_label("spectral kurtosis [-]")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("level")
        lo, hi = self.best_band_hz
        ax.set_title(f"best band {lo:.0f}-{hi:.0f} Hz, kurtosis {self.best_kurtosis:.2f}", fontsize=9)
        return ax


def _spectrum(x, *, taper: float = 0.0, prewhiten: bool = False):
    """rfft of the record (mean removed; Tukey-tapered by ``taper``; with ``prewhiten`` its
    magnitude set to 1, phase kept: cepstral pre-whitening, which removes the discrete gear
    lines and the transfer path's colour and keeps impulsive content)."""
    import scipy.signal

    nfft = scipy.fft.next_fast_len(len(x), real=True)
    y = x - np.mean(x)
    if taper > 0:
        y = y * scipy.signal.windows.tukey(len(y), taper)
    spec = scipy.fft.rfft(y, nfft)
    if prewhiten:
        mag = np.abs(spec)
        spec = np.where(mag > 1e-300 * max(float(mag.max()), 1e-300), spec / np.maximum(mag, 1e-300), 0.0)
    return spec, nfft


def band_envelope(spec, nfft, n, fs, band_hz, *, min_rate_hz: float = 0.0):
    """Complex envelope (analytic signal shifted to baseband) of one band from the record's
    rfft ``spec``. Returns ``(c, fs_env)``: samples of ``|c| = |analytic band-pass signal|``
    (unit of the record) at rate ``fs_env`` Hz covering the record's duration."""
    lo, hi = band_hz
    k0 = int(np.ceil(lo * nfft / fs))
    k1 = int(np.floor(hi * nfft / fs)) + 1
    k1 = min(k1, len(spec))
    nb = max(k1 - k0, 1)
    need = max(2 * nb, int(np.ceil(2 * min_rate_hz * nfft / fs)), 8)
    length = scipy.fft.next_fast_len(need)
    buf = np.zeros(length, dtype=complex)
    buf[:nb] = 2.0 * spec[k0:k0 + nb]
    if k0 == 0:
        buf[0] /= 2.0
    c = scipy.fft.ifft(buf) * (length / nfft)
    fs_env = fs * length / nfft
    keep = int(np.floor(n * length / nfft))
    return c[:max(keep, 2)], fs_env


def _kurt(c, trim: float = END_TRIM):
    """Spectral kurtosis of a complex envelope and its mean power ``E|c|^2``, the first and
    last ``trim`` of the record left out."""
    k = int(trim * len(c))
    if k and len(c) - 2 * k >= 8:
        c = c[k:len(c) - k]
    p = c.real ** 2 + c.imag ** 2
    m2 = np.mean(p)
    return (float(np.mean(p * p) / (m2 * m2) - 2.0) if m2 > 0 else 0.0), m2


def fast_kurtogram(x, fs, *, max_level: int | None = None, band_hz=None,
                   min_band_width_hz: float | None = None, prewhiten: bool = False) -> Kurtogram:
    """Fast kurtogram of a record.

    Parameters
    ----------
    x : array_like
        Samples (any unit).
    fs : float
        Sample rate, Hz.
    max_level : int, optional
        Deepest integer level (bands ``fs / 2^(max_level+1)`` Hz wide). Default: as deep
        as leaves at least 256 envelope samples per band, at most 8.
    band_hz : (float, float), optional
        Only bands inside this range are candidates for the best band, Hz.
    min_band_width_hz : float, optional
        Only bands at least this wide are candidates, Hz (e.g. twice the highest fault
        frequency wanted in the envelope spectrum).
    prewhiten : bool
        Cepstral pre-whitening of the record first (unit magnitude spectrum).

    The record is Tukey-tapered (:data:`TAPER`) and each band's kurtosis leaves out the
    first and last :data:`END_TRIM` of its envelope (filter transients at the ends).

    Returns
    -------
    Kurtogram
    """
    x = as_signal(x)
    fs = as_fs(fs)
    return _kurtogram(x, fs, _spectrum(x, taper=TAPER, prewhiten=prewhiten), max_level=max_level,
                      band_hz=band_hz, min_band_width_hz=min_band_width_hz)


def _kurtogram(x, fs, spectrum, *, max_level=None, band_hz=None, min_band_width_hz=None) -> Kurtogram:
    """:func:`fast_kurtogram` of a checked record; ``spectrum`` is ``_spectrum(x)`` when the
    caller already has it (else computed here)."""
    n = len(x)
    if max_level is None:
        max_level = int(np.clip(np.floor(np.log2(n / 256)) - 1, 1, 8))
    max_level = int(max_level)
    if max_level < 1 or (n >> (max_level + 1)) < 16:
        raise field_error("max_level", f"must be between 1 and {int(np.log2(n / 16)) - 1} for "
                          f"a record of {n} samples", max_level)
    spec, nfft = _spectrum(x, taper=TAPER) if spectrum is None else spectrum
    levels, widths, kurt = [0.0], [fs / 2], []
    for k in range(1, max_level + 1):
        levels += [float(k), k + np.log2(3) - 1]
        widths += [fs / 2 ** (k + 1), fs / (3 * 2 ** k)]
    levels, widths = levels[:-1], widths[:-1]  # stop at the last integer level
    best = (-np.inf, None, None)
    for lev, bw in zip(levels, widths):
        nbands = int(round(fs / 2 / bw))
        ks = np.empty(nbands)
        power = np.empty(nbands)
        for i in range(nbands):
            c, _ = band_envelope(spec, nfft, n, fs, (i * bw, (i + 1) * bw))
            ks[i], power[i] = _kurt(c)
        # bands with almost no energy (anti-alias roll-off, empty spectrum) give meaningless
        # kurtosis from rounding and edge effects: not candidates
        alive = power >= EMPTY_BAND_RATIO * np.median(power)
        for i in range(nbands):
            band = (i * bw, (i + 1) * bw)
            ok = alive[i] and (band_hz is None or (band[0] >= band_hz[0] - 1e-9
                                                   and band[1] <= band_hz[1] + 1e-9)) \
                and (min_band_width_hz is None or bw >= min_band_width_hz - 1e-9)
            if ok and ks[i] > best[0]:
                best = (ks[i], band, lev)
        kurt.append(ks)
    if best[1] is None:
        raise field_error("band_hz", "must leave at least one candidate band", band_hz)
    return Kurtogram(np.array(levels), np.array(widths), kurt, fs, best[1], float(best[0]), best[2])
