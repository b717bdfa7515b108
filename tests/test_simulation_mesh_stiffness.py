"""Mesh stiffness waveforms, their harmonic content and planet mesh phasing."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.errors import InputError
from cmtools.simulation import (fourier_mesh_stiffness, planet_mesh_phases,
                                rectangular_mesh_stiffness)

P = np.arange(2**14) / 2**14


def _fft_amplitudes(k, n_max):
    c = np.fft.rfft(k) / k.size
    return 2 * np.abs(c[1:n_max + 1])


@pytest.mark.parametrize("eps", [1.6242, 1.9342, 1.5984])
def test_rectangular_wave_from_contact_ratio(eps):
    ms = rectangular_mesh_stiffness(0.73e8, eps, stiffness_ratio=1.6)
    k = ms(P)
    assert k.mean() == pytest.approx(0.73e8, rel=1e-3)              # mean as given
    assert np.mean(k == ms.high_n_m) == pytest.approx(eps - 1, abs=1e-3)  # double contact
    assert ms.high_n_m / ms.low_n_m == pytest.approx(1.6)
    # closed-form harmonics 2 dk |sin(pi h d)|/(pi h) against the FFT of the waveform
    np.testing.assert_allclose(ms.harmonic_amplitudes(6), _fft_amplitudes(k, 6),
                               rtol=2e-3, atol=1e-4 * ms.peak_to_peak_n_m)


def test_half_duty_has_no_even_harmonics():
    ms = rectangular_mesh_stiffness(1e8, 1.5, 2.0)
    orders, amps = ms.significant_harmonics(8, rel_threshold=0.01)
    assert list(orders) == [1, 3, 5, 7]
    assert amps[1] / amps[0] == pytest.approx(1 / 3)


def test_fourier_waveform_round_trip():
    ms = fourier_mesh_stiffness(2e9, [2e8, 5e7, 1e6], [0.3, -1.0, 2.0])
    amps = _fft_amplitudes(ms(P), 4)
    np.testing.assert_allclose(amps[:3], [2e8, 5e7, 1e6], rtol=1e-9)
    assert amps[3] < 1e-3
    orders, _ = ms.significant_harmonics(10, rel_threshold=0.02)
    assert list(orders) == [1, 2]
    tab = ms.table(1024)
    assert tab.mean() == pytest.approx(0.0, abs=1e-3)


def test_planet_phases_parker_lin():
    # 3 equally spaced planets: Z_sun=22 -> delays 0, 1/3, 2/3; Z_ring=84 (divisible) -> 0
    gs, gr = planet_mesh_phases(22, 84, 3)
    np.testing.assert_allclose(gs, [0, 1 / 3, 2 / 3], atol=1e-12)
    np.testing.assert_allclose(gr, [0, 0, 0], atol=1e-12)
    gs, gr = planet_mesh_phases(22, 86, [0.0, np.pi / 2])
    np.testing.assert_allclose(gs, [0, 0.5], atol=1e-12)
    np.testing.assert_allclose(gr, [0, 0.5], atol=1e-12)


@pytest.mark.parametrize("kwargs", [dict(contact_ratio=2.3), dict(contact_ratio=0.9),
                                    dict(stiffness_ratio=0.5)])
def test_bad_mesh_parameters(kwargs):
    args = dict(mean_n_m=1e8, contact_ratio=1.6, stiffness_ratio=1.5) | kwargs
    with pytest.raises(InputError):
        rectangular_mesh_stiffness(**args)


def test_truncated_fourier_series_of_rectangle_matches_its_fft():
    ms = rectangular_mesh_stiffness(2.02e9, 1.6616, 1.5)
    tr = ms.truncated(4)
    c_rect = np.fft.rfft(ms(P))[1:5]
    c_tr = np.fft.rfft(tr(P))[1:5]
    np.testing.assert_allclose(c_tr, c_rect, rtol=2e-3, atol=1e-4 * abs(c_rect).max())
    assert tr(P).mean() == pytest.approx(2.02e9, rel=1e-9)


def test_step_grid_aliasing_of_the_rectangular_wave_is_sinc_squared():
    """The integrator sees a rectangular mesh wave through the hat function of its step
    grid: harmonic h (frequency h f) reaches the steps scaled by sinc^2(h f dt), and the
    step grid folds it to |h f - m / dt|. For seed 003's stage 3 (326.52 Hz) at the 79.872
    kHz step of a 2048 Hz record, harmonic 242 folds to 854.021 Hz: with the hat it arrives
    at 1.17e-4 of its amplitude (closed form, measured to 1 %), where a plain step-window
    average (sinc) let 1.08e-2 through and put an unexplained 0.02 m/s^2 line into gear3's
    vibration. In-band harmonic 2 keeps sinc^2 = 1 - 2.2e-4."""
    from cmtools.simulation.newmark import TimeVaryingMesh

    f, fs = 326.5205741626794, 79872.0
    ms = rectangular_mesh_stiffness(1.1e7, 1.5984, 1.5)
    tvm = TimeVaryingMesh(vector=np.ones(1), stiffness=ms, frequency_hz=f)
    n = 2**20
    k = tvm.stiffness_at_steps(n, 1.0 / fs)
    w = np.hanning(n)
    t = np.arange(n) / fs

    def amplitude_at(freq):
        return 2 * abs(np.sum(w * k * np.exp(-2j * np.pi * freq * t))) / w.sum()

    amps = ms.harmonic_amplitudes(242)
    x242 = 242 * f / fs
    alias_hz = fs - 242 * f
    assert alias_hz == pytest.approx(854.021, abs=1e-3)
    assert amplitude_at(alias_hz) == pytest.approx(amps[241] * np.sinc(x242) ** 2, rel=0.01)
    assert np.sinc(x242) ** 2 / abs(np.sinc(x242)) < 0.011       # 40 dB below the box
    assert amplitude_at(2 * f) == pytest.approx(amps[1] * np.sinc(2 * f / fs) ** 2, rel=1e-4)
