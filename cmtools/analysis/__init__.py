"""Signal analysis: spectra, wavelet packets, envelope, order tracking, peaks.

Functions over numpy arrays and a sample rate ``fs`` (Hz); every result is a small
dataclass with ``.to_frame()`` and ``.plot(ax=None)``.
"""

from .peaks import Peaks, find_peaks, noise_floor
from .spectrum import Spectrum, amplitude_spectrum, psd, rms_spectrum, zoom_spectrum
from .timefreq import Cepstrum, Spectrogram, cepstrum, spectrogram
from .units import (STANDARD_GRAVITY, acceleration_factor, convert_acceleration,
                    integrate_to_velocity, velocity_spectrum)

__all__ = [
    "Spectrum", "amplitude_spectrum", "rms_spectrum", "psd", "zoom_spectrum",
    "Spectrogram", "Cepstrum", "spectrogram", "cepstrum",
    "STANDARD_GRAVITY", "acceleration_factor", "convert_acceleration", "velocity_spectrum",
    "integrate_to_velocity",
    "Peaks", "find_peaks", "noise_floor",
]
