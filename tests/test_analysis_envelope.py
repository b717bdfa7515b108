"""Envelope spectrum and fast kurtogram on a synthetic bearing fault with known answers."""

import numpy as np
import pytest

from cmtools.analysis import envelope_spectrum, fast_kurtogram, find_peaks

FS = 20_000.0
RATE_HZ = 87.3          # impact repetition (e.g. BPFO)
RESONANCE_HZ = 4_200.0  # structural resonance excited by the impacts


def bearing_fault(n=100_000, seed=0):
    """Decaying 4.2 kHz bursts at 87.3 Hz, plus a strong 50 Hz shaft line and noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    x = np.zeros(n)
    tb = np.arange(int(0.004 * FS)) / FS
    burst = np.exp(-tb * 1500.0) * np.sin(2 * np.pi * RESONANCE_HZ * tb)
    for t0 in np.arange(0.01, n / FS - 0.01, 1 / RATE_HZ):
        i = int(round(t0 * FS))
        x[i:i + len(burst)] += burst * (1 + 0.1 * rng.standard_normal())
    return x + 2.0 * np.sin(2 * np.pi * 50.0 * t) + 0.15 * rng.standard_normal(n)


def test_kurtogram_picks_the_resonance_band():
    kg = fast_kurtogram(bearing_fault(), FS)
    lo, hi = kg.best_band_hz
    assert lo <= RESONANCE_HZ <= hi
    assert kg.best_kurtosis > 1.0
    assert hi - lo <= FS / 4
    df = kg.to_frame()
    assert df["kurtosis"].max() == pytest.approx(kg.best_kurtosis)


def test_gaussian_noise_has_near_zero_spectral_kurtosis():
    kg = fast_kurtogram(np.random.default_rng(1).standard_normal(100_000), FS, max_level=4)
    assert max(np.max(np.abs(k)) for k in kg.kurtosis[:5]) < 0.2


@pytest.mark.parametrize("band", ["kurtogram", (3000.0, 5500.0)])
def test_envelope_spectrum_finds_the_impact_rate_and_harmonic(band):
    es = envelope_spectrum(bearing_fault(), FS, band_hz=band, fmax_hz=500.0)
    pk = find_peaks(es.spectrum, band_hz=(5.0, 500.0))
    for h in (1, 2):
        i = pk.nearest(h * RATE_HZ, 0.02 * h * RATE_HZ)
        assert i is not None
        assert abs(pk.frequency_hz[i] / (h * RATE_HZ) - 1) < 2e-3
    assert pk.nearest(50.0, 1.0) is None  # the shaft line is not an envelope line
    assert es.spectrum.frequency_hz[-1] <= 500.0


def test_envelope_amplitude_of_an_am_signal_is_the_modulation_depth():
    # x = (1 + m cos 2 pi fm t) sin 2 pi fc t: envelope line at fm with amplitude m
    n = 100_000
    t = np.arange(n) / FS
    x = (1 + 0.3 * np.cos(2 * np.pi * 40.0 * t)) * np.sin(2 * np.pi * 3000.0 * t)
    es = envelope_spectrum(x, FS, band_hz=(2500.0, 3500.0), window="flattop")
    assert es.spectrum.value_at(40.0) == pytest.approx(0.3, rel=2e-3)
    assert es.envelope.mean() == pytest.approx(1.0, rel=1e-3)


def test_envelope_plot_and_table():
    import matplotlib

    matplotlib.use("Agg")
    es = envelope_spectrum(bearing_fault(40_000), FS, unit="m/s^2")
    ax = es.plot(markers={"BPFO": RATE_HZ})
    assert "Hz" in ax.get_xlabel() and "m/s^2" in ax.get_ylabel()
    assert list(es.to_frame().columns) == ["frequency_hz", "amplitude"]
    assert fast_kurtogram(bearing_fault(40_000), FS).plot().get_xlabel() == "frequency [Hz]"


def test_kurtogram_on_the_central_samples_of_a_long_record_finds_the_same_band():
    """``kurtogram_options={"max_samples": N}``: the band of an impact train's resonance is
    found from the central N samples as from the whole record, and the envelope spectrum
    is still of the whole record (its resolution 1 / duration)."""
    from cmtools.analysis import envelope_spectrum

    fs, seconds, rate, f_res = 12_000.0, 12.0, 97.0, 3000.0
    n = int(fs * seconds)
    x = np.random.default_rng(8).standard_normal(n) * 0.3
    tb = np.arange(120) / fs
    burst = np.exp(-0.04 * 2 * np.pi * f_res * tb) * np.sin(2 * np.pi * f_res * tb)
    for i in (np.arange(0, seconds, 1 / rate) * fs).astype(int)[:-1]:
        x[i:i + burst.size] += burst[:n - i]
    full = envelope_spectrum(x, fs, fmax_hz=400.0)
    part = envelope_spectrum(x, fs, fmax_hz=400.0, kurtogram_options={"max_samples": 1 << 15})
    assert full.band_hz == part.band_hz and full.band_hz[0] <= f_res <= full.band_hz[1]
    assert part.spectrum.resolution_hz == pytest.approx(1 / seconds, rel=0.01)
    np.testing.assert_array_equal(full.amplitude, part.amplitude)
