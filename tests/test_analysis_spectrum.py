"""Spectra: scaling against closed forms, Parseval, Welch against scipy, units, velocity."""

import numpy as np
import pytest
import scipy.signal

from cmtools.analysis import (acceleration_factor, amplitude_spectrum, cepstrum, convert_acceleration,
                              integrate_to_velocity, psd, rms_spectrum, spectrogram,
                              velocity_spectrum, zoom_spectrum)

FS = 2000.0


def tone(n, f, a=1.0, phase=0.3, fs=FS):
    t = np.arange(n) / fs
    return a * np.sin(2 * np.pi * f * t + phase)


@pytest.mark.parametrize("window", ["flattop", "hann", "rect", "hamming", "blackmanharris"])
def test_bin_centred_tone_reads_its_amplitude_for_every_window(window):
    n = 4000  # fast length: no padding, 250.0 Hz is bin 500 exactly
    s = amplitude_spectrum(tone(n, 250.0, 3.0), FS, window=window)
    assert s.nfft == n and s.resolution_hz == pytest.approx(0.5)
    assert s.value_at(250.0) == pytest.approx(3.0, rel=1e-9)


def test_flattop_reads_amplitude_between_bins_within_0p1_percent():
    n = 10007  # prime: padded to a fast length
    s = amplitude_spectrum(tone(n, 123.456, 2.0), FS, window="flattop")
    assert s.nfft > n
    assert s.values.max() == pytest.approx(2.0, rel=1e-3)
    assert s.resolution_hz == pytest.approx(FS / n)


def test_rms_spectrum_is_amplitude_over_sqrt2():
    s = rms_spectrum(tone(4000, 250.0, 3.0), FS, window="hann")
    assert s.value_at(250.0) == pytest.approx(3.0 / np.sqrt(2), rel=1e-9)
    assert s.rms() == pytest.approx(3.0 / np.sqrt(2), rel=1e-3)


@pytest.mark.parametrize("n", [4096, 4001])
def test_parseval_rect_window_is_exact(n):
    x = np.random.default_rng(1).standard_normal(n) + 0.3
    s = amplitude_spectrum(x, FS, window="rect", nfft=n, detrend=None)
    assert s.mean_square() == pytest.approx(np.mean(x ** 2), rel=1e-12)


def test_parseval_windowed_and_padded_noise_within_2_percent():
    x = np.random.default_rng(2).standard_normal(100_003)
    for w in ("hann", "flattop"):
        s = amplitude_spectrum(x, FS, window=w)
        assert s.mean_square() == pytest.approx(np.var(x), rel=0.02)


def test_welch_equals_scipy_and_integrates_to_variance():
    x = np.random.default_rng(3).standard_normal(50_000) * 2.0 + tone(50_000, 300.0)
    p = psd(x, FS, nperseg=1024, unit="m/s^2")
    f, ref = scipy.signal.welch(x, FS, nperseg=1024)
    np.testing.assert_allclose(p.values, ref, rtol=1e-10, atol=1e-14 * ref.max())
    assert p.value_unit == "(m/s^2)^2/Hz"
    assert p.mean_square() == pytest.approx(np.var(x), rel=0.02)
    assert p.resolution_hz == pytest.approx(FS / 1024)


def test_float32_input_stays_float32_and_accurate():
    x = tone(8000, 250.0, 1.5).astype(np.float32)
    s = amplitude_spectrum(x, FS, window="flattop")
    assert s.values.dtype == np.float32
    assert s.value_at(250.0) == pytest.approx(1.5, rel=1e-5)


def test_zoom_spectrum_matches_tone_and_keeps_resolution():
    n = 8000
    x = tone(n, 100.3, 1.0) + tone(n, 103.1, 0.5)
    z = zoom_spectrum(x, FS, (99.0, 105.0), n_points=6001, window="flattop")  # amplitude
    zh = zoom_spectrum(x, FS, (99.0, 105.0), n_points=6001, window="hann")    # frequency
    assert z.resolution_hz == pytest.approx(FS / n) and z.bin_width_hz == pytest.approx(0.001)
    for lo, hi, f, a in ((99.0, 101.5, 100.3, 1.0), (102.0, 105.0, 103.1, 0.5)):
        m = (z.frequency_hz >= lo) & (z.frequency_hz <= hi)
        assert np.max(z.values[m]) == pytest.approx(a, rel=1e-3)
        assert zh.frequency_hz[m][np.argmax(zh.values[m])] == pytest.approx(f, abs=0.0015)


def test_spectrogram_of_steady_tone_reads_amplitude():
    sg = spectrogram(tone(20_000, 250.0, 2.0), FS, nperseg=400, window="hann")
    k = np.argmin(np.abs(sg.frequency_hz - 250.0))
    np.testing.assert_allclose(sg.amplitude[:, k], 2.0, rtol=1e-6)
    assert sg.resolution_hz == pytest.approx(5.0)
    assert sg.time_s[0] == pytest.approx(0.1)


def test_cepstrum_finds_harmonic_spacing():
    n = 20_000
    t = np.arange(n) / FS
    x = sum(np.sin(2 * np.pi * 40.0 * k * t) for k in range(1, 20))
    x = x + 0.01 * np.random.default_rng(0).standard_normal(n)
    c = cepstrum(x, FS)
    q = (c.quefrency_s > 0.005) & (c.quefrency_s < 0.1)
    background = np.median(np.abs(c.cepstrum[q]))
    for k in (1, 2, 3):  # rahmonics at k / 40 Hz
        i = int(round(k / 40.0 * FS))
        assert c.cepstrum[i] > 8 * background
        assert c.cepstrum[i] == np.max(c.cepstrum[i - 3:i + 4])


def test_g_to_si_and_back():
    assert acceleration_factor("g", "m/s^2") == 9.80665
    np.testing.assert_allclose(convert_acceleration(convert_acceleration([1.0, 2.0], "g", "m/s^2"),
                                                    "m/s^2", "g"), [1.0, 2.0])
    s = amplitude_spectrum(tone(4000, 250.0, 1.0), FS, window="hann", unit="g")
    assert convert_acceleration(s, "g", "m/s^2").value_at(250.0) == pytest.approx(9.80665)
    p = convert_acceleration(psd(tone(4000, 250.0), FS, unit="g"), "g", "m/s^2")
    assert p.unit == "m/s^2"


def test_velocity_by_frequency_domain_integration_matches_closed_form():
    # a = A sin(2 pi f t) [m/s^2]  ->  v = -A/(2 pi f) cos(2 pi f t) [m/s]
    n, f, a = 8000, 50.0, 3.0
    acc = tone(n, f, a, phase=0.0)
    s = amplitude_spectrum(acc, FS, window="flattop", unit="m/s^2")
    v = velocity_spectrum(s, f_min_hz=10.0)
    assert v.unit == "mm/s"
    assert v.value_at(f) == pytest.approx(a / (2 * np.pi * f) * 1e3, rel=1e-6)
    vg = velocity_spectrum(amplitude_spectrum(acc / 9.80665, FS, window="flattop", unit="g"))
    assert vg.value_at(f) == pytest.approx(v.value_at(f), rel=1e-9)
    vt = integrate_to_velocity(acc, FS, unit="m/s^2", f_min_hz=10.0)
    t = np.arange(n) / FS
    np.testing.assert_allclose(vt, -a / (2 * np.pi * f) * 1e3 * np.cos(2 * np.pi * f * t), atol=1e-9)


def test_plots_have_labelled_axes():
    import matplotlib

    matplotlib.use("Agg")
    s = amplitude_spectrum(tone(4000, 250.0), FS, unit="m/s^2", quantity="acceleration")
    ax = s.plot()
    assert "Hz" in ax.get_xlabel() and "m/s^2" in ax.get_ylabel()
    ax = psd(tone(4000, 250.0), FS, unit="m/s^2").plot()
    assert "Hz" in ax.get_ylabel() and ax.get_yscale() == "log"
    assert list(s.to_frame().columns) == ["frequency_hz", "amplitude"]
