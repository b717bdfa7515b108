"""Bad input: one-line InputError naming the field; NaN gaps are never treated as data."""

import numpy as np
import pytest

from cmtools.analysis import (amplitude_spectrum, cepstrum, envelope_spectrum, fast_kurtogram,
                              node_spectra, order_spectrum, psd, spectrogram,
                              stationary_wavelet_packet, wavelet_packet, zoom_spectrum)
from cmtools.errors import InputError

FS = 1000.0
GOOD = np.sin(np.arange(4096) * 0.3)

CALLS = {
    "amplitude_spectrum": lambda x: amplitude_spectrum(x, FS),
    "psd": lambda x: psd(x, FS),
    "zoom_spectrum": lambda x: zoom_spectrum(x, FS, (10.0, 20.0)),
    "spectrogram": lambda x: spectrogram(x, FS, nperseg=min(64, max(len(x), 4))),
    "cepstrum": lambda x: cepstrum(x, FS),
    "wavelet_packet": lambda x: wavelet_packet(x, FS, level=2),
    "node_spectra": lambda x: node_spectra(x, FS, level=2),
    "stationary_wavelet_packet": lambda x: stationary_wavelet_packet(x, FS, level=2),
    "envelope_spectrum": lambda x: envelope_spectrum(x, FS, band_hz=(100.0, 200.0)),
    "fast_kurtogram": lambda x: fast_kurtogram(x, FS),
    "order_spectrum": lambda x: order_spectrum(x, FS, speed_rpm=600.0),
}


def one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("name", sorted(CALLS))
def test_empty_constant_and_nan_records_are_refused(name):
    call = CALLS[name]
    with pytest.raises(InputError) as e:
        call(np.array([]))
    assert one_line(e).startswith("x: must not be empty")
    with pytest.raises(InputError) as e:
        call(np.full(4096, 2.5))
    assert one_line(e).startswith("x: must not be constant") and "2.5" in str(e.value)
    bad = GOOD.copy()
    bad[1000:1010] = np.nan
    with pytest.raises(InputError) as e:
        call(bad)
    msg = one_line(e)
    assert msg.startswith("x: must be finite") and "10 non-finite samples, first at index 1000" in msg


def test_record_too_short_for_the_wavelet_level():
    with pytest.raises(InputError) as e:
        wavelet_packet(GOOD[:500], FS, level=8)
    msg = one_line(e)
    assert msg.startswith("level: must be between 1 and 5 for a record of 500 samples with sym8")
    assert msg.endswith("got 8")
    with pytest.raises(InputError, match="band_width_hz: needs level 10"):
        wavelet_packet(GOOD[:500], FS, band_width_hz=0.9)


@pytest.mark.parametrize("call,field", [
    (lambda: amplitude_spectrum(GOOD, -1.0), "fs"),
    (lambda: amplitude_spectrum(GOOD, FS, window="nonsense"), "window"),
    (lambda: amplitude_spectrum(GOOD, FS, nfft=10), "nfft"),
    (lambda: amplitude_spectrum(np.ones((3, 3)), FS), "x"),
    (lambda: zoom_spectrum(GOOD, FS, (300.0, 900.0)), "band_hz"),
    (lambda: wavelet_packet(GOOD, FS, wavelet="bior2.2"), "wavelet"),
    (lambda: wavelet_packet(GOOD, FS, wavelet="nope"), "wavelet"),
    (lambda: order_spectrum(GOOD, FS), "speed_rpm"),
    (lambda: order_spectrum(GOOD, FS, speed_rpm=-5.0), "speed_rpm"),
    (lambda: order_spectrum(GOOD, FS, tacho=np.zeros(4096) + np.r_[1.0, np.zeros(4095)]), "tacho"),
    (lambda: envelope_spectrum(GOOD, FS, band_hz="best"), "band_hz"),
])
def test_bad_parameters_name_their_field(call, field):
    with pytest.raises(InputError) as e:
        call()
    assert one_line(e).startswith(f"{field}: ")
