"""Envelope spectrum (band-pass + Hilbert demodulation) for bearing and impact faults.

The band is given, or chosen by the fast kurtogram (maximum spectral kurtosis). The
envelope ``|x_bp + j H(x_bp)|`` is computed in the frequency domain (one FFT of the record,
one short inverse FFT at a decimated rate covering the band and the wanted envelope
frequencies); its amplitude spectrum (mean removed, Hann window) shows the repetition
rates of impacts (BPFO, BPFI, ...) and their modulations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.errors import field_error

from ._checks import as_band, as_fs, as_positive, as_signal
from ._plot import envelope_plot, unit_label
from .kurtogram import TAPER, Kurtogram, _kurtogram, _spectrum, band_envelope
from .spectrum import Spectrum, amplitude_spectrum

__all__ = ["EnvelopeSpectrum", "envelope_spectrum"]


@dataclass(eq=False)
class EnvelopeSpectrum:
    """Envelope spectrum of a record.

    Attributes
    ----------
    spectrum : Spectrum
        Amplitude spectrum of the envelope (unit of the record), Hz.
    band_hz : (float, float)
        Demodulation band, Hz.
    envelope : ndarray
        Envelope samples (unit of the record) at ``envelope_fs_hz``.
    envelope_fs_hz : float
        Sample rate of the envelope, Hz.
    kurtogram : Kurtogram or None
        When the band was chosen by spectral kurtosis.
    band_kurtosis : float
        Spectral kurtosis of the band's complex envelope.
    """

    spectrum: Spectrum
    band_hz: tuple
    envelope: np.ndarray
    envelope_fs_hz: float
    kurtogram: Kurtogram | None
    band_kurtosis: float

    @property
    def frequency_hz(self):
        return self.spectrum.frequency_hz

    @property
    def amplitude(self):
        return self.spectrum.values

    def to_frame(self):
        """``pandas.DataFrame``: frequency_hz, amplitude (envelope amplitude spectrum)."""
        return self.spectrum.to_frame()

    def plot(self, ax=None, *, fmax_hz: float | None = 500.0, markers: dict | None = None):
        """Envelope spectrum up to ``fmax_hz`` with optional vertical ``markers``
        ``{label: frequency_hz}`` (e.g. expected BPFO)."""
        s = self.spectrum
        return envelope_plot(ax, s.frequency_hz, s.values, self.band_hz,
                             label="envelope spectrum", fmax_hz=fmax_hz, markers=markers,
                             ylabel=unit_label("envelope amplitude (peak)", s.unit))


def envelope_spectrum(x, fs, *, band_hz="kurtogram", fmax_hz: float | None = None,
                      window: str = "hann", unit: str = "", quantity: str = "",
                      kurtogram_options: dict | None = None, prewhiten: bool = False,
                      squared: bool = False) -> EnvelopeSpectrum:
    """Envelope spectrum of a record.

    Parameters
    ----------
    x : array_like
        Samples in ``unit`` (typically acceleration).
    fs : float
        Sample rate, Hz.
    band_hz : (float, float) or "kurtogram"
        Demodulation band, Hz; ``"kurtogram"`` (default) picks the band of maximum
        spectral kurtosis with :func:`fast_kurtogram` (``kurtogram_options`` passed on;
        ``max_samples`` there: the kurtogram analyses only the central ``max_samples`` of a
        longer record -- the band's kurtosis is a property of the impacts, not of the record's
        length -- while the envelope is of the whole record).
    fmax_hz : float, optional
        Highest envelope frequency wanted, Hz (the envelope's sample rate covers at least
        twice this and twice the band width). Default: the band width.
    window : str
        Window of the envelope's amplitude spectrum (default ``"hann"``).
    prewhiten : bool
        Cepstral pre-whitening (unit magnitude spectrum, phase kept) before the kurtogram
        and the demodulation: gear lines and the transfer path's colour go, impacts stay.
        The envelope is then in relative units.
    squared : bool
        Spectrum of the squared envelope ``|c|^2`` (unit squared) instead of ``|c|``: the
        squared envelope spectrum, which has no rectification harmonics of noise.

    The kurtogram analyses the record Tukey-tapered, band kurtoses without the record's ends
    (:func:`cmtools.analysis.fast_kurtogram`); the envelope itself is of the whole record.

    Returns
    -------
    EnvelopeSpectrum
    """
    p, fs_env, band, kurt, kg = _squared_envelope(x, fs, band_hz, fmax_hz,
                                                  kurtogram_options, prewhiten)
    env = np.sqrt(p)
    es = amplitude_spectrum(p if squared else env, fs_env, window=window,
                            unit=(f"({unit})^2" if unit else "") if squared else unit,
                            quantity=quantity or ("squared envelope" if squared else "envelope"))
    if fmax_hz is not None:
        keep = es.frequency_hz <= fmax_hz
        es.frequency_hz, es.values = es.frequency_hz[keep], es.values[keep]
    es.metadata.update({"band_hz": band, "kurtosis": kurt, "prewhitened": bool(prewhiten),
                        "squared": bool(squared)})
    return EnvelopeSpectrum(es, band, env, fs_env, kg, kurt)


def _squared_envelope(x, fs, band_hz="kurtogram", fmax_hz=None, kurtogram_options=None,
                      prewhiten=False):
    """The demodulation behind :func:`envelope_spectrum` (and the normalised SES of
    :func:`cmtools.indicators.squared_envelope_spectrum`): checks the inputs, picks the band
    (given, or the fast kurtogram's on the Tukey-tapered record) and returns
    ``(p, fs_env, band, band_kurtosis, kurtogram)``: ``p = |c|^2`` of the band's complex
    envelope at ``fs_env`` Hz (covering ``fmax_hz`` and the band width), the band's
    spectral kurtosis, and the :class:`Kurtogram` (None for a given band)."""
    x = as_signal(x)
    fs = as_fs(fs)
    kg = None
    if isinstance(band_hz, str):
        if band_hz != "kurtogram":
            raise field_error("band_hz", "must be (low_hz, high_hz) or 'kurtogram'", band_hz)
        opts = dict(kurtogram_options or {})
        cap = opts.pop("max_samples", None)
        xk = x
        if cap is not None and x.size > int(cap):
            start = (x.size - int(cap)) // 2
            xk = x[start:start + int(cap)]
        kg = _kurtogram(xk, fs, _spectrum(xk, taper=TAPER, prewhiten=prewhiten), **opts)
        band = kg.best_band_hz
    else:
        band = as_band(band_hz, fs)
    rate = 0.0 if fmax_hz is None else as_positive(fmax_hz, "fmax_hz")
    spec, nfft = _spectrum(x, prewhiten=prewhiten)
    c, fs_env = band_envelope(spec, nfft, len(x), fs, band, min_rate_hz=max(rate, band[1] - band[0]))
    p = c.real ** 2 + c.imag ** 2
    kurt = float(np.mean(p * p) / np.mean(p) ** 2 - 2.0)
    return p, fs_env, band, kurt, kg
