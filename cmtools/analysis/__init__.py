"""Signal analysis: spectra, wavelet packets, envelope, order tracking, peaks.

Functions over numpy arrays and a sample rate ``fs`` (Hz); every result is a small
dataclass with ``.to_frame()`` and ``.plot(ax=None)``.
"""

from ._speed import WARNING_CODES
from .bearing_envelope import BearingEnvelope, bearing_path
from .envelope import EnvelopeSpectrum, envelope_spectrum
from .identify import (REPORTING_THRESHOLD, Identification, combination_products, identify,
                       match_peaks, natural_frequency_candidates, refine_speed)
from .kurtogram import Kurtogram, fast_kurtogram
from .orders import (AngleSignal, OrderSpectrum, SpeedProfile, order_spectrum, resample_to_angle,
                     speed_from_signal, speed_from_tacho)
from .peaks import Peaks, find_peaks, noise_floor
from .spectrum import Spectrum, amplitude_spectrum, psd, rms_spectrum, zoom_spectrum
from .timefreq import Cepstrum, Spectrogram, cepstrum, spectrogram
from .stationary import StationaryWaveletPacket, stationary_wavelet_packet
from .units import (STANDARD_GRAVITY, acceleration_factor, convert_acceleration,
                    integrate_to_velocity, velocity_spectrum)
from .wavelet import NodeSpectra, WaveletPacket, default_level, node_spectra, nominal_bands, wavelet_packet

__all__ = [
    "Spectrum", "amplitude_spectrum", "rms_spectrum", "psd", "zoom_spectrum",
    "Spectrogram", "Cepstrum", "spectrogram", "cepstrum",
    "STANDARD_GRAVITY", "acceleration_factor", "convert_acceleration", "velocity_spectrum",
    "integrate_to_velocity",
    "Peaks", "find_peaks", "noise_floor",
    "WaveletPacket", "NodeSpectra", "wavelet_packet", "node_spectra", "default_level", "nominal_bands",
    "StationaryWaveletPacket", "stationary_wavelet_packet",
    "Kurtogram", "fast_kurtogram", "EnvelopeSpectrum", "envelope_spectrum",
    "BearingEnvelope", "bearing_path",
    "SpeedProfile", "AngleSignal", "OrderSpectrum", "speed_from_tacho", "speed_from_signal",
    "resample_to_angle", "order_spectrum",
    "Identification", "identify", "match_peaks", "refine_speed", "natural_frequency_candidates",
    "combination_products",
    "REPORTING_THRESHOLD", "WARNING_CODES",
]
