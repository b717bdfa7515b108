"""Wavelet packets: reconstruction, energy, Hz bands (seed 003), effective bands, node spectra."""

import numpy as np
import pytest
import pywt
import scipy.fft

from cmtools.analysis import (default_level, node_spectra, stationary_wavelet_packet, wavelet_packet)
from cmtools.analysis import _wpfilters as wf

FS = 1000.0  # seed 003 setting: sym8, fs = 1000 Hz


def tones(n, spec, seed=0, noise=0.0):
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    x = noise * rng.standard_normal(n)
    for f, a in spec:
        x = x + a * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return x


@pytest.mark.parametrize("n,level", [(4096, 5), (5003, 6), (20_000, 8)])
def test_perfect_reconstruction_and_energy_conservation(n, level):
    x = np.random.default_rng(n).standard_normal(n)
    wp = wavelet_packet(x, FS, level=level)
    scale = np.max(np.abs(x))
    assert np.max(np.abs(wp.reconstruct() - x)) < 1e-10 * scale
    assert np.sum(wp.energy) == pytest.approx(np.mean(x ** 2), rel=1e-10)
    total = sum(wp.node_signal(b) for b in range(wp.n_nodes))
    assert np.max(np.abs(total - x)) < 1e-10 * scale


def test_frequency_order_is_pywavelets_freq_order():
    x = np.random.default_rng(0).standard_normal(2048)
    wp = wavelet_packet(x, FS, level=4)
    ref = pywt.WaveletPacket(np.r_[x, np.zeros(wp.n_padded - len(x))], "sym8",
                             mode="periodization", maxlevel=4)
    for b, node in enumerate(ref.get_level(4, order="freq")):
        assert wp.path(b) == node.path
        np.testing.assert_allclose(wp.node_coefficients(b), node.data, rtol=0, atol=1e-12)


@pytest.mark.parametrize("level,band,tone_hz", [(3, (312.5, 375.0), 326.5),
                                                (5, (15.625, 31.25), 25.2),
                                                (8, (0.0, 1.953125), 0.9)])
def test_seed003_bands(level, band, tone_hz):
    """Srikanth & Sekhar 2016: level 3 band 312.5-375 Hz holds the 326.5 Hz mesh, level 5
    band 15.625-31.25 Hz the 25.2 Hz mesh, level 8 band 0-1.95 Hz the 0.2-1.8 Hz lines."""
    wp = wavelet_packet(np.random.default_rng(1).standard_normal(8192), FS, level=level)
    nb = wp.nominal_bands_hz
    b = int(tone_hz // wp.band_width_hz)
    assert tuple(nb[b]) == pytest.approx(band)
    eff = wp.effective_bands().iloc[b]
    assert eff.effective_low_hz <= tone_hz <= eff.effective_high_hz
    assert eff.low_3db_hz <= tone_hz <= eff.high_3db_hz
    split = wp.tone_split(tone_hz)
    assert np.argmax(split) == b and split[b] > 0.85


def test_seed003_level6_83p8_hz_is_a_labelling_slip_not_leakage():
    """The paper puts the 83.8 Hz mesh in 85.94-93.75 Hz at level 6. The filter cascade says
    83.8 Hz is in the nominal band 78.125-85.94 Hz (node 10): that node receives 90 % of the
    tone's power, the paper's node 11 only 4 %, and 83.8 Hz lies outside node 11's effective
    band (90 % energy) and -3 dB band. The reference README (section D) agrees: paper error."""
    wp = wavelet_packet(np.random.default_rng(2).standard_normal(8192), FS, level=6)
    eb = wp.effective_bands(0.9)
    assert (eb.nominal_low_hz[11], eb.nominal_high_hz[11]) == pytest.approx((85.9375, 93.75))
    split = wp.tone_split(83.8)
    assert split[10] == pytest.approx(0.896, abs=0.005)
    assert split[11] == pytest.approx(0.040, abs=0.005)
    assert not eb.effective_low_hz[11] <= 83.8 <= eb.effective_high_hz[11]
    assert not eb.low_3db_hz[11] <= 83.8 <= eb.high_3db_hz[11]
    assert eb.effective_low_hz[10] <= 83.8 <= eb.effective_high_hz[10]
    # the decomposition of an actual 83.8 Hz tone agrees with the filter prediction
    x = tones(1 << 15, [(83.8, 1.0)])
    share = wavelet_packet(x, FS, level=6).energy
    share = share / share.sum()
    assert share[10] > 0.8 and share[11] < 0.1


@pytest.mark.parametrize("level", [3, 6])
def test_effective_band_of_each_node_contains_the_tones_that_leak_into_it(level):
    rng = np.random.default_rng(level)
    n = 1 << 14
    eb = wavelet_packet(np.ones(n) + rng.standard_normal(n), FS, level=level).effective_bands(0.9)
    checked = 0
    for f in rng.uniform(1.0, 499.0, 25):
        wp = wavelet_packet(tones(n, [(f, 1.0)], seed=int(f * 10)), FS, level=level)
        share = wp.energy / wp.energy.sum()
        predicted = wp.tone_split(f)
        assert np.max(np.abs(share - predicted)) < 0.1   # decimation makes it phase-dependent
        for b in np.flatnonzero(share >= eb.edge_gain.values + 0.1):
            assert eb.effective_low_hz[b] <= f <= eb.effective_high_hz[b]
            checked += 1
    assert checked >= 25
    # the edge gain is the node's power gain at its effective-band edges
    wp = wavelet_packet(np.random.default_rng(0).standard_normal(n), FS, level=level)
    for b in range(0, wp.n_nodes, max(1, wp.n_nodes // 8)):
        for edge in (eb.effective_low_hz[b], eb.effective_high_hz[b]):
            if 0 < edge < FS / 2:
                assert wp.tone_split(edge)[b] == pytest.approx(eb.edge_gain[b], rel=0.05)


def test_power_gains_sum_to_one_at_every_frequency():
    wp = wavelet_packet(np.random.default_rng(3).standard_normal(4096), FS, level=5)
    _, g = wp.power_gain()
    np.testing.assert_allclose(g.sum(axis=0), 1.0, atol=1e-12)


@pytest.mark.parametrize("n,level", [(20_000, 6), (8191, 8)])
def test_node_spectra_from_coefficients_equal_reconstruct_plus_fft(n, level):
    x = tones(n, [(83.8, 1.0), (326.5, 0.5), (25.2, 0.3)], noise=0.1)
    wp = wavelet_packet(x, FS, level=level)
    ns = wp.spectra()
    w = pywt.Wavelet("sym8")
    worst = 0.0
    for b in range(wp.n_nodes):
        r = wp._natural(b)
        y = wp.coefficients[r]
        for bit in wf.path_bits(r, level)[::-1]:  # full padded length, no trimming
            y = pywt.idwt(None, y, w, "periodization") if bit else pywt.idwt(y, None, w, "periodization")
        ref = np.abs(scipy.fft.rfft(y)) * 2 / n
        f, a = ns.node(b)
        k0 = ns.node_start[b]
        ref = ref[k0:k0 + len(a)]
        inner = slice(1 if k0 == 0 else 0, len(a) - (1 if b == wp.n_nodes - 1 else 0))  # DC/Nyquist halved
        worst = max(worst, np.max(np.abs(ref[inner] - a[inner])) / np.max(ref))
    assert worst < 1e-14   # measured 7e-16 (sym8, levels 6 and 8)


def test_windowed_node_spectra_read_tone_amplitudes():
    n = 50_000
    x = tones(n, [(83.8, 1.0), (326.5, 0.5), (25.2, 0.3)], noise=0.01) + 5.0 * tones(n, [(0.9, 1.0)])
    ns = node_spectra(x, FS, level=6, window="flattop")
    wp = wavelet_packet(x[:4096], FS, level=6)
    for f, a in [(83.8, 1.0), (326.5, 0.5), (25.2, 0.3)]:
        b = int(ns.node_of_frequency(f))
        ff, aa = ns.node(b)
        i = np.argmax(aa)
        assert ff[i] == pytest.approx(f, abs=ns.resolution_hz)
        # analysis + synthesis through the node's path: amplitude x node power gain at f
        assert aa[i] == pytest.approx(a * wp.tone_split(f)[b], rel=0.01)


def test_default_level_from_band_width_and_record_length():
    assert default_level(100_000, FS, band_width_hz=7.8125) == 6
    assert default_level(100_000, FS, band_width_hz=8.0) == 6
    assert default_level(100_000, FS) == 8
    assert default_level(300, FS) == pywt.dwt_max_level(300, 16)


def test_stationary_packets_reconstruct_conserve_energy_and_are_shift_invariant():
    n = 4096
    x = tones(n, [(83.8, 1.0), (326.5, 0.5)], noise=0.2)
    s = stationary_wavelet_packet(x, FS, level=4)
    assert np.max(np.abs(s.reconstruct() - x)) < 1e-10
    assert s.energy.sum() == pytest.approx(np.mean(x ** 2), rel=1e-10)
    shifted = stationary_wavelet_packet(np.roll(x, 37), FS, level=4)
    np.testing.assert_allclose(shifted.coefficients, np.roll(s.coefficients, 37, axis=1), atol=1e-10)
    # energy split of a tone equals the filter power gain (no decimation aliasing)
    t1 = stationary_wavelet_packet(tones(1 << 14, [(83.8, 1.0)]), FS, level=6)
    share = t1.energy / t1.energy.sum()
    wp = wavelet_packet(np.ones(4096) + np.arange(4096) % 7, FS, level=6)
    np.testing.assert_allclose(share, wp.tone_split(83.8), atol=5e-3)


def test_wavelet_results_tables_and_plots():
    import matplotlib

    matplotlib.use("Agg")
    wp = wavelet_packet(tones(4096, [(83.8, 1.0)]), FS, level=4, unit="m/s^2")
    df = wp.to_frame()
    assert {"nominal_low_hz", "effective_low_hz", "low_3db_hz", "edge_gain", "energy_fraction"} <= set(df.columns)
    assert df.energy_fraction.sum() == pytest.approx(1.0)
    for ax in (wp.plot(), wp.spectra().plot(), stationary_wavelet_packet(np.arange(512.0) % 5, FS, level=3).plot()):
        assert "Hz" in ax.get_xlabel() or "Hz" in ax.get_ylabel()
