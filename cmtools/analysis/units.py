"""Unit conversion for vibration: g <-> m/s^2, acceleration -> velocity (mm/s).

Velocity is obtained by integration in the frequency domain (divide by ``j 2 pi f``) with a
high-pass edge ``f_min_hz`` below which the integral is set to zero (ISO 10816/20816
vibration severity uses 10 Hz - 1 kHz; low edges amplify the noise floor by 1/f).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.fft

from cmtools.errors import field_error

from ._checks import as_fs, as_positive, as_signal
from .spectrum import Spectrum

__all__ = ["STANDARD_GRAVITY", "acceleration_factor", "convert_acceleration",
           "velocity_spectrum", "integrate_to_velocity"]

#: standard gravity, m/s^2 (ISO 80000-3)
STANDARD_GRAVITY = 9.80665

_ACC_TO_SI = {"m/s^2": 1.0, "m/s2": 1.0, "m/s**2": 1.0, "mm/s^2": 1e-3, "mm/s2": 1e-3,
              "g": STANDARD_GRAVITY, "mg": 1e-3 * STANDARD_GRAVITY}


def acceleration_factor(from_unit: str, to_unit: str) -> float:
    """Multiplier converting an acceleration from ``from_unit`` to ``to_unit``.

    Units: ``"g"``, ``"mg"``, ``"m/s^2"``, ``"mm/s^2"`` (``g`` = 9.80665 m/s^2).
    """
    for name, u in (("from_unit", from_unit), ("to_unit", to_unit)):
        if u not in _ACC_TO_SI:
            raise field_error(name, f"must be one of {sorted(set(_ACC_TO_SI))}", u)
    return _ACC_TO_SI[from_unit] / _ACC_TO_SI[to_unit]


def convert_acceleration(values, from_unit: str, to_unit: str):
    """Convert acceleration values (array or Spectrum of amplitude/rms) between units.

    Parameters
    ----------
    values : array_like or Spectrum
        Acceleration in ``from_unit``; a PSD Spectrum is scaled by the factor squared.
    from_unit, to_unit : str
        ``"g"``, ``"mg"``, ``"m/s^2"`` or ``"mm/s^2"``.
    """
    k = acceleration_factor(from_unit, to_unit)
    if isinstance(values, Spectrum):
        kk = k * k if values.scaling == "psd" else k
        return dataclasses.replace(values, values=values.values * kk, unit=to_unit)
    return np.asarray(values) * k


def velocity_spectrum(spectrum: Spectrum, *, f_min_hz: float = 10.0,
                      f_max_hz: float | None = None) -> Spectrum:
    """Velocity amplitude (mm/s) from an acceleration amplitude/RMS spectrum.

    ``v(f) = a(f) / (2 pi f)``, in mm/s, zero outside ``[f_min_hz, f_max_hz]``.

    Parameters
    ----------
    spectrum : Spectrum
        Acceleration spectrum (``unit`` one of ``g, mg, m/s^2, mm/s^2``), scaling
        ``"amplitude"`` or ``"rms"`` (kept).
    f_min_hz : float
        High-pass edge, Hz (> 0).
    f_max_hz : float, optional
        Low-pass edge, Hz.

    Returns
    -------
    Spectrum
        ``unit="mm/s"``, ``quantity="velocity"``.
    """
    if spectrum.scaling == "psd":
        raise field_error("spectrum.scaling", "must be 'amplitude' or 'rms'", spectrum.scaling)
    f_min_hz = as_positive(f_min_hz, "f_min_hz")
    k = acceleration_factor(spectrum.unit or "m/s^2", "m/s^2") * 1e3
    f = spectrum.frequency_hz
    keep = f >= f_min_hz
    if f_max_hz is not None:
        keep &= f <= float(f_max_hz)
    v = np.zeros_like(spectrum.values, dtype=np.float64)
    v[keep] = spectrum.values[keep] * k / (2 * np.pi * f[keep])
    return dataclasses.replace(spectrum, values=v, unit="mm/s", quantity="velocity")


def _acceleration_rfft(x, fs: float, unit: str):
    """rfft of an acceleration record in m/s^2 (mean removed, zero-padded to the next fast
    length): ``(frequency_hz, spectrum, nfft)``. The one transform behind
    :func:`integrate_to_velocity` and the band RMS (:func:`_power`, :func:`_band_rms`)."""
    k = acceleration_factor(unit, "m/s^2")
    nfft = scipy.fft.next_fast_len(len(x), real=True)
    spec = scipy.fft.rfft((x - x.mean()) * k, nfft)
    return np.arange(len(spec)) * fs / nfft, spec, nfft


def _power(x, fs: float, unit: str):
    """One-sided power per bin of an acceleration record, (m/s^2)^2, scaled so that the sum
    over every bin is the record's mean square (Parseval): ``(frequency_hz, power)``."""
    f, spec, nfft = _acceleration_rfft(x, fs, unit)
    p = (spec.real ** 2 + spec.imag ** 2) * (2.0 / (len(x) * nfft))
    p[0] /= 2.0
    if nfft % 2 == 0:
        p[-1] /= 2.0
    return f, p


def _band_rms(f, p, band_hz, velocity: bool) -> float:
    """RMS over the bins of ``[lo, hi]`` Hz (edges inclusive, DC left out) of a :func:`_power`
    spectrum: acceleration in m/s^2, or velocity (each bin divided by ``(2 pi f)^2``) in mm/s."""
    m = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0)
    if velocity:
        return 1e3 * float(np.sqrt(np.sum(p[m] / (2 * np.pi * f[m]) ** 2)))
    return float(np.sqrt(np.sum(p[m])))


def integrate_to_velocity(x, fs, *, unit: str = "m/s^2", f_min_hz: float = 10.0,
                          f_max_hz: float | None = None) -> np.ndarray:
    """Velocity signal (mm/s) from an acceleration signal by frequency-domain integration.

    Parameters
    ----------
    x : array_like
        Acceleration samples in ``unit``.
    fs : float
        Sample rate, Hz.
    unit : str
        ``"g"``, ``"mg"``, ``"m/s^2"`` or ``"mm/s^2"``.
    f_min_hz, f_max_hz : float
        Pass band of the integration, Hz (content outside is removed).

    Returns
    -------
    ndarray
        Velocity, mm/s, same length as ``x`` (periodic extension: taper long records'
        ends if their edges matter).

    Notes
    -----
    The same transform gives the velocity band RMS :func:`cmtools.indicators.band_rms`: the
    RMS of this signal equals it when ``len(x)`` is a fast FFT length and the band lies below
    the Nyquist frequency (zero padding otherwise moves a little of the band's power past the
    record's end).
    """
    x = as_signal(x)
    fs = as_fs(fs)
    f_min_hz = as_positive(f_min_hz, "f_min_hz")
    f, spec, nfft = _acceleration_rfft(x, fs, unit)
    keep = f >= f_min_hz
    if f_max_hz is not None:
        keep &= f <= float(f_max_hz)
    spec[~keep] = 0
    spec[keep] *= 1e3 / (2j * np.pi * f[keep])
    return scipy.fft.irfft(spec, nfft)[:len(x)]
