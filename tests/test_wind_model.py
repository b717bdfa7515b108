"""Hub wind model (seed 003 eqs 1-9): spectra, Shinozuka synthesis, ramp, gust, filters."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, signal

from cmtools.errors import InputError
from cmtools.wind import (WindSpec, gust, kaimal_psd, ramp, rotational_sampling_response,
                          spatial_filter_response, time_grid, von_karman_psd, wind_speed)

# module-scoped fixtures are built once: the module runs on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("wind_model")

SPEC = WindSpec.srikanth2016()


@pytest.mark.parametrize("psd", [von_karman_psd, kaimal_psd])
def test_psd_integrates_to_sigma_squared(psd):
    # closed-form normalisation: int_0^inf S df = sigma^2 (one-sided)
    total, _ = integrate.quad(lambda f: psd(f, 0.6, 64.5, 6.0), 0, np.inf, limit=400)
    assert total == pytest.approx(0.36, rel=2e-3)


def test_psd_low_frequency_level_and_table1_derived_values():
    # S(0) = 4 sigma^2 L / U for both spectra; Table 1 derived numbers (reference README D)
    assert von_karman_psd(0.0, 0.6, 64.5, 6.0) == pytest.approx(4 * 0.36 * 64.5 / 6)
    assert kaimal_psd(0.0, 0.6, 64.5, 6.0) == pytest.approx(4 * 0.36 * 64.5 / 6)
    assert SPEC.sigma_m_s == pytest.approx(0.6)
    assert SPEC.spatial_b_s == pytest.approx(6.0667, abs=1e-4)
    assert SPEC.omega_r_rad_s == pytest.approx(5.6549, abs=1e-4)
    assert SPEC.gust_frequency_hz == pytest.approx(0.2)


@pytest.fixture(scope="module", params=["von_karman", "kaimal"])
def ensemble(request):
    """20 records of 600 s at 10 Hz of pure (unfiltered) Table 1 turbulence."""
    spec = WindSpec.srikanth2016(ramp_amplitude_m_s=0.0, gust_amplitude_m_s=0.0,
                                 n_components=600, spectrum=request.param)
    t = time_grid(600.0, 10.0)
    return spec, np.array([wind_speed(spec, t, seed).turbulence for seed in range(20)])


def test_turbulence_std_is_intensity_times_mean(ensemble):
    spec, u = ensemble
    # ensemble RMS about the true (zero) mean: the record mean is part of the process
    rms = np.sqrt(np.mean(u**2))
    assert rms == pytest.approx(spec.turbulence_intensity * spec.mean_speed_m_s, rel=0.03)


def test_turbulence_spectrum_matches_target_in_bands(ensemble):
    spec, u = ensemble
    f, p = signal.welch(u, fs=10.0, nperseg=4096, axis=-1)
    p = p.mean(axis=0)
    edges = np.geomspace(0.01, 1.0, 7)
    psd = von_karman_psd if spec.spectrum == "von_karman" else kaimal_psd
    target = psd(f, spec.sigma_m_s, spec.length_scale_m, spec.mean_speed_m_s)
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        assert p[band].mean() == pytest.approx(target[band].mean(), rel=0.20), (lo, hi)


def test_ramp_and_gust_follow_eqs_2_and_3():
    t = np.array([0.0, 2.5, 3.75, 5.0, 6.25, 7.5, 9.0])
    # eq 2: Ar (t - Ti)/(Ts - Ti) on [Ti, Ts]; held after Ts (physical form) or 0 (printed)
    np.testing.assert_allclose(ramp(t, 4.0, 2.5, 7.5), [0, 0, 1, 2, 3, 4, 4], atol=1e-12)
    np.testing.assert_allclose(ramp(t, 4.0, 2.5, 7.5, hold=False), [0, 0, 1, 2, 3, 4, 0],
                               atol=1e-12)
    # eq 3: Ag/2 (1 - cos(2 pi (t - Ti)/(Ts - Ti))): 0, Ag/2 at a quarter, Ag at the middle
    np.testing.assert_allclose(gust(t, 7.0, 2.5, 7.5), [0, 0, 3.5, 7.0, 3.5, 0, 0], atol=1e-12)
    # without turbulence the effective wind is exactly U + ramp + gust (not filtered)
    spec = WindSpec.srikanth2016(turbulence_intensity=0.0)
    tt = time_grid(10.0, 20.0)
    w = wind_speed(spec, tt, 0)
    np.testing.assert_allclose(w.speed, 6.0 + ramp(tt, 4, 2.5, 7.5) + gust(tt, 7, 2.5, 7.5),
                               atol=1e-12)


def _h1_analog(f, b, a=0.55):
    s = 2j * np.pi * f
    return (np.sqrt(2) + b * s) / ((np.sqrt(2) + np.sqrt(a) * b * s) * (1 + b * s / np.sqrt(a)))


def _h2_analog(f, wr, wd):
    s = 2j * np.pi * f
    return (wr**2 + wd**2) * (s + wr) ** 2 / (wr**2 * (s + wd + 1j * wr) * (s + wd - 1j * wr))


def test_filters_unit_dc_gain_and_h2_amplifies_at_3p():
    fs = 50.0
    b, wr, wd = SPEC.spatial_b_s, SPEC.omega_r_rad_s, SPEC.rotor_damping_rad_s
    assert abs(spatial_filter_response([0.0], fs, b)[0]) == pytest.approx(1.0, abs=1e-9)
    assert abs(rotational_sampling_response([0.0], fs, wr, wd)[0]) == pytest.approx(1.0, abs=1e-9)
    f = np.linspace(0.01, 5.0, 5000)
    g2 = np.abs(rotational_sampling_response(f, fs, wr, wd))
    assert f[np.argmax(g2)] == pytest.approx(0.9, abs=0.02)      # 3P of 18 rpm
    # closed form peak 2 (wr^2 + wd^2)/(wd sqrt(wd^2 + 4 wr^2)) = 6.59 (README D: 6.6x)
    peak = 2 * (wr**2 + wd**2) / (wd * np.sqrt(wd**2 + 4 * wr**2))
    assert abs(rotational_sampling_response([0.9], fs, wr, wd)[0]) == pytest.approx(peak, rel=1e-3)
    # bilinear with pre-warping: exact at the warp frequency, close to the analog elsewhere
    f_warp = wr / (2 * np.pi)
    assert rotational_sampling_response([f_warp], fs, wr, wd)[0] == pytest.approx(
        _h2_analog(f_warp, wr, wd), rel=1e-9)
    ff = np.array([0.05, 0.26])
    np.testing.assert_allclose(spatial_filter_response(ff, fs, b), _h1_analog(ff, b), rtol=2e-3)
    np.testing.assert_allclose(spatial_filter_response([2.0], fs, b), _h1_analog(2.0, b), rtol=1e-2)
    assert abs(spatial_filter_response([0.26], fs, b)[0]) == pytest.approx(0.10, abs=0.01)


def test_filtered_turbulence_gains_match_filters():
    # the turbulence after H1*H2 has the spectrum |H1 H2|^2 times the hub spectrum
    spec = WindSpec.srikanth2016(ramp_amplitude_m_s=0.0, gust_amplitude_m_s=0.0,
                                 n_components=600)
    t = time_grid(600.0, 10.0)
    ws = [wind_speed(spec, t, seed) for seed in range(6)]
    f, p_in = signal.welch(np.array([w.turbulence for w in ws]), fs=10.0, nperseg=2048)
    _, p_out = signal.welch(np.array([w.turbulence_filtered for w in ws]), fs=10.0, nperseg=2048)
    ratio = p_out.mean(0) / p_in.mean(0)
    h = np.abs(spatial_filter_response(f, 10.0, spec.spatial_b_s)
               * rotational_sampling_response(f, 10.0, spec.omega_r_rad_s,
                                              spec.rotor_damping_rad_s)) ** 2
    band = (f > 0.02) & (f < 1.5)
    np.testing.assert_allclose(ratio[band], h[band], rtol=0.15)


def test_filtering_the_gust_too_cuts_it_to_2_m_s():
    # the paper's literal order (filter U + u_r + u_g + u_t) would flatten the Table 1 gust
    spec = WindSpec.srikanth2016(turbulence_intensity=0.0, ramp_amplitude_m_s=0.0,
                                 filter_deterministic=True)
    w = wind_speed(spec, time_grid(20.0, 25.0), 0)
    assert (w.speed - 6.0).max() == pytest.approx(2.08, abs=0.02)
    assert w.speed.min() == pytest.approx(6.0, abs=1e-9)     # unit DC gain, no undershoot


def test_same_seed_bit_identical_different_seed_differs():
    t = time_grid(20.0, 20.0)
    a, b, c = (wind_speed(SPEC, t, s).speed for s in (7, 7, 8))
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("field,value", [("turbulence_intensity", 1.2),
                                         ("turbulence_intensity", -0.1),
                                         ("mean_speed_m_s", 0.0), ("spectrum", "dryden"),
                                         ("gust_stop_s", 1.0)])
def test_bad_wind_settings_raise_one_line(field, value):
    with pytest.raises(InputError, match=field) as err:
        WindSpec.srikanth2016(**{field: value})
    assert "\n" not in str(err.value)


def test_non_uniform_times_rejected():
    with pytest.raises(InputError, match="uniformly"):
        wind_speed(SPEC, np.array([0.0, 0.1, 0.3]), 0)
