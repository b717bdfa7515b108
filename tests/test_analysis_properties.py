"""Property tests: Parseval and perfect reconstruction for arbitrary lengths and data."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cmtools.analysis import amplitude_spectrum, wavelet_packet
from cmtools.analysis._fft import rfft_abs

lengths = st.integers(min_value=64, max_value=3000)
seeds = st.integers(min_value=0, max_value=2 ** 32 - 1)


@settings(max_examples=40, deadline=None)
@given(n=lengths, seed=seeds)
def test_parseval_for_any_length(n, seed):
    x = np.random.default_rng(seed).standard_normal(n) * 3 + 1
    s = amplitude_spectrum(x, 100.0, window="rect", nfft=n, detrend=None)
    assert np.isclose(s.mean_square(), np.mean(x ** 2), rtol=1e-11)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(min_value=2, max_value=3000).map(lambda k: 2 * k), seed=seeds)
def test_lean_rfft_magnitude_equals_numpy(n, seed):
    x = np.random.default_rng(seed).standard_normal(n)
    ref = np.abs(np.fft.rfft(x))
    assert np.max(np.abs(rfft_abs(x.copy()) - ref)) <= 1e-13 * ref.max()


@settings(max_examples=25, deadline=None)
@given(n=lengths, level=st.integers(min_value=1, max_value=6), seed=seeds)
def test_wavelet_packets_reconstruct_any_length(n, level, seed):
    import pywt

    x = np.random.default_rng(seed).standard_normal(n)
    level = min(level, pywt.dwt_max_level(n, 8))
    wp = wavelet_packet(x, 1000.0, level=level, wavelet="db4")
    assert np.max(np.abs(wp.reconstruct() - x)) < 1e-10
    assert np.isclose(wp.energy.sum(), np.mean(x ** 2), rtol=1e-10)
