"""Peaks: tones of known amplitude and frequency in noise; half-power damping."""

import numpy as np
import pytest

from cmtools.analysis import amplitude_spectrum, find_peaks, noise_floor

FS = 5000.0
TONES = [(137.21, 1.0), (612.77, 0.25), (1503.4, 0.05), (2222.22, 0.6)]


def record(n, seed=0, noise=0.002):
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    x = noise * rng.standard_normal(n)
    for f, a in TONES:
        x += a * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return x


@pytest.mark.parametrize("n", [50_000, 49_999])
def test_flattop_amplitude_within_1_percent_and_frequency_within_0p1_bin(n):
    s = amplitude_spectrum(record(n), FS, window="flattop")
    pk = find_peaks(s)
    assert len(pk) == len(TONES)  # and no noise peak
    for f, a in TONES:
        i = pk.nearest(f, 5 * s.resolution_hz)
        assert i is not None
        assert abs(pk.amplitude[i] / a - 1) < 0.01
        assert abs(pk.frequency_hz[i] - f) / s.resolution_hz < 0.1


@pytest.mark.parametrize("window", ["hann", "rect", "blackmanharris"])
def test_other_windows_interpolate_frequency_within_0p1_bin(window):
    s = amplitude_spectrum(record(40_000, seed=4), FS, window=window)
    pk = find_peaks(s, max_peaks=20)
    for f, a in TONES:
        i = pk.nearest(f, 3 * s.resolution_hz)
        assert abs(pk.frequency_hz[i] - f) / s.resolution_hz < 0.1
        assert abs(pk.amplitude[i] / a - 1) < 0.02


def test_sidelobes_of_a_strong_tone_are_not_peaks():
    n = 40_000
    t = np.arange(n) / FS
    x = 100.0 * np.sin(2 * np.pi * 1000.37 * t) + 1e-4 * np.random.default_rng(1).standard_normal(n)
    pk = find_peaks(amplitude_spectrum(x, FS, window="hann"))
    assert len(pk) == 1 and pk.frequency_hz[0] == pytest.approx(1000.37, abs=0.01)


def test_noise_floor_is_the_running_median():
    v = np.abs(np.random.default_rng(2).standard_normal(100_000))
    fl = noise_floor(v, 500)
    assert np.median(fl) == pytest.approx(np.median(v), rel=0.02)


def test_half_power_damping_of_a_single_dof_response():
    # impulse response of a 1-DOF oscillator: f_n = 300 Hz, zeta = 0.02 (half-power width
    # 2 zeta f = 12 Hz, many bins at 0.1 Hz resolution)
    fs, n, fn, zeta = 5000.0, 50_000, 300.0, 0.02
    t = np.arange(n) / fs
    wn = 2 * np.pi * fn
    wd = wn * np.sqrt(1 - zeta ** 2)
    x = np.exp(-zeta * wn * t) * np.sin(wd * t)
    s = amplitude_spectrum(x, fs, window="rect", detrend=None)
    pk = find_peaks(s, max_peaks=1, floor_width_hz=500.0)  # floor window >> resonance width
    assert pk.frequency_hz[0] == pytest.approx(fn * np.sqrt(1 - 2 * zeta ** 2), rel=2e-3)
    assert pk.damping_ratio[0] == pytest.approx(zeta, rel=0.03)
    # a pure tone is not resolvable: no damping reported
    pk2 = find_peaks(amplitude_spectrum(np.sin(2 * np.pi * 300.3 * t), fs, window="hann"))
    assert np.isnan(pk2.damping_ratio[0])


def test_peaks_table_and_plot():
    import matplotlib

    matplotlib.use("Agg")
    pk = find_peaks(amplitude_spectrum(record(20_000), FS, unit="m/s^2"))
    df = pk.to_frame()
    assert {"frequency_hz", "amplitude", "snr_db", "damping_ratio"} <= set(df.columns)
    ax = pk.plot()
    assert "Hz" in ax.get_xlabel() and "m/s^2" in ax.get_ylabel()


def test_a_slow_transient_inside_the_main_lobe_of_0_hz_is_not_a_line():
    # a 1 - cos bump over the middle of the record (the seed 003 gust) has its Hann-windowed
    # maximum about 1.4 bins from 0 Hz: the mean and trend, not a resolvable line (without
    # the main-lobe rule it was reported there). A tone at 40 bins is still found.
    n = 40_000
    t = np.arange(n) / FS
    T = n / FS
    bump = np.where((t > 0.25 * T) & (t < 0.75 * T), 1 - np.cos(2 * np.pi * (t - 0.25 * T) / (0.5 * T)), 0)
    x = 50.0 * bump + 0.5 * np.sin(2 * np.pi * 40.0 / T * t) \
        + 1e-6 * np.random.default_rng(2).standard_normal(n)
    s = amplitude_spectrum(x - x.mean(), FS, window="hann")
    pk = find_peaks(s)
    assert pk.frequency_hz.min() >= 2.0 * s.resolution_hz     # Hann main lobe: 2 bins
    assert pk.nearest(40.0 / T, 0.1 * s.resolution_hz) is not None
