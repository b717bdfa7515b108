"""Closed forms of the condition indicators: statistics, TSA noise reduction and derived
signals, gear indicators, band RMS (Parseval) and zone verdicts.

Every signal is built here from its definition (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.errors import InputError
from cmtools.indicators import (band_rms, crest_factor, difference_signal, ensemble_from_moments,
                                fm4, gear_indicators, kurtosis, m6a, m8a, na4, order_amplitudes,
                                overall_values, regular_signal, residual_signal, sideband_index,
                                sideband_level_factor, time_synchronous_average, zone_of, zone_table)
from cmtools.indicators.tsa import SynchronousAverage

RNG = np.random.default_rng(20261216)


# -- statistics -------------------------------------------------------------------------

def test_kurtosis_is_three_for_gaussian_noise_and_one_and_a_half_for_a_sine():
    n = 400_000
    g = RNG.normal(size=n)
    # standard error of the sample kurtosis of Gaussian noise: sqrt(24 / n) = 0.0077
    assert kurtosis(g) == pytest.approx(3.0, abs=5 * np.sqrt(24 / n))
    # higher normalised moments: 15 and 105 (standard errors sqrt(10170/n) = 0.16, ~5 for m8)
    assert m6a(g) == pytest.approx(15.0, abs=5 * np.sqrt(10170 / n))
    assert m8a(g) == pytest.approx(105.0, rel=0.15)
    t = np.arange(1000) / 1000
    s = np.sin(2 * np.pi * 7 * t)                       # whole periods: exact moments
    assert kurtosis(s) == pytest.approx(1.5, abs=1e-12)
    assert crest_factor(s) == pytest.approx(np.sqrt(2), rel=1e-6)


# -- TSA ---------------------------------------------------------------------------------

FS, F_SHAFT, Z = 20_000.0, 25.0, 37


def _mesh(t, phase=0.0):
    return (np.sin(2 * np.pi * Z * F_SHAFT * t + phase) + 0.4 * np.sin(2 * np.pi * 2 * Z * F_SHAFT * t)
            + 0.3 * np.sin(2 * np.pi * F_SHAFT * t))


def test_tsa_lowers_white_non_synchronous_noise_by_sqrt_n():
    n_rev = 400
    n = int(n_rev / F_SHAFT * FS) + 10
    noise = RNG.normal(size=n)
    tsa = time_synchronous_average(noise, FS, speed_rpm=60 * F_SHAFT, samples_per_rev=1024)
    assert tsa.n_averages == n_rev
    ratio = np.std(tsa.values) / tsa.angle_rms
    # relative error of an RMS from 1024 independent samples: 1/sqrt(2048) = 2.2 %
    assert ratio * np.sqrt(tsa.n_averages) == pytest.approx(1.0, rel=0.10)


def test_tsa_at_varying_speed_recovers_the_synchronous_waveform():
    # speed ramp 20 -> 30 Hz; the order-37 component has amplitude 1, order 3 amplitude 0.5
    t = np.arange(int(8 * FS)) / FS
    f = 20 + 10 * t / t[-1]
    theta = np.cumsum(f) / FS
    x = np.sin(2 * np.pi * Z * theta) + 0.5 * np.cos(2 * np.pi * 3 * theta) + 0.2 * RNG.normal(size=len(t))
    tsa = time_synchronous_average(x, FS, speed_rpm=60 * f, samples_per_rev=512)
    orders, amp = order_amplitudes(tsa)
    assert amp[Z] == pytest.approx(1.0, rel=0.01)
    assert amp[3] == pytest.approx(0.5, rel=0.01)
    # a tacho once per revolution gives the same average
    tacho = (np.mod(theta, 1.0) < 0.05).astype(float)
    tsa2 = time_synchronous_average(x, FS, tacho=tacho, samples_per_rev=512)
    assert order_amplitudes(tsa2)[1][Z] == pytest.approx(1.0, rel=0.01)


def _tsa_of(values, spr):
    return SynchronousAverage(np.asarray(values, float), spr, 1, 1, 1.0, 1.0, "s", "m/s^2")


def test_regular_residual_difference_partition_the_average():
    spr = 2048
    a = np.arange(spr) / spr
    rng = np.random.default_rng(3)
    x = 0.7 + rng.normal(size=spr)                       # every order present
    tsa = _tsa_of(x, spr)
    reg = regular_signal(tsa, [Z])
    res = residual_signal(tsa, [Z])
    dif = difference_signal(tsa, [Z], n_sidebands=2)
    np.testing.assert_allclose(reg + res + x.mean(), x, atol=1e-12)   # exact partition
    spec = np.fft.rfft(x)
    kept = {1, 2, 3} | {h * Z for h in range(1, 1024 // Z + 1)}
    sb = {h * Z + s for h in range(1, 1024 // Z + 1) for s in (-2, -1, 1, 2)} - kept
    np.testing.assert_allclose(np.abs(np.fft.rfft(reg))[sorted(kept)], np.abs(spec)[sorted(kept)], rtol=1e-9)
    others = sorted(set(range(1, 1025)) - kept)
    assert np.max(np.abs(np.fft.rfft(reg))[others]) < 1e-9
    d = np.abs(np.fft.rfft(dif))
    assert np.max(d[sorted(kept | sb | {0})]) < 1e-9
    rest = sorted(set(range(1, 1025)) - kept - sb)
    np.testing.assert_allclose(d[rest], np.abs(spec)[rest], rtol=1e-9)
    del a


def test_fm4_is_three_for_mesh_harmonics_in_noise_and_large_with_one_impulsive_tooth():
    n_rev = 200
    t = np.arange(int(n_rev / F_SHAFT * FS) + 5) / FS
    healthy = _mesh(t) + 0.5 * RNG.normal(size=len(t))
    spr = 4096
    g = gear_indicators(time_synchronous_average(healthy, FS, speed_rpm=1500, samples_per_rev=spr),
                        {"mesh": Z})
    # difference signal = averaged Gaussian noise: kurtosis 3 +- 5 sqrt(24 / 4096) (about 0.38)
    assert g.value("fm4") == pytest.approx(3.0, abs=5 * np.sqrt(24 / spr))
    assert g.value("m6a") == pytest.approx(15.0, rel=0.35)
    phase = np.mod(F_SHAFT * t, 1.0)
    tooth = 0.6 * np.exp(-0.5 * ((phase - 0.3) / 0.002) ** 2)       # one tooth, once per rev
    bad = gear_indicators(time_synchronous_average(healthy + tooth, FS, speed_rpm=1500,
                                                   samples_per_rev=spr), {"mesh": Z})
    assert bad.value("fm4") > 10.0
    assert bad.value("m6a") > 10 * g.value("m6a")
    assert bad.value("energy_ratio") > 1.3 * g.value("energy_ratio")   # tooth energy adds to d


def test_sideband_index_and_level_factor_from_known_lines():
    spr = 1024
    a = np.arange(spr) / spr
    x = 2.0 * np.cos(2 * np.pi * Z * a) + 0.3 * np.cos(2 * np.pi * (Z - 1) * a) + 0.1 * np.cos(2 * np.pi * (Z + 1) * a)
    tsa = _tsa_of(x, spr)
    assert sideband_index(tsa, Z) == pytest.approx(0.2, rel=1e-9)
    assert sideband_level_factor(tsa, Z) == pytest.approx(0.4 / np.std(x), rel=1e-9)
    g = gear_indicators(tsa, {"m": Z})
    # FM0: peak-to-peak / mesh amplitude; peak-to-peak of the sum reaches 2 (2 + 0.3 + 0.1) at angle 0
    assert g.value("fm0") == pytest.approx((x.max() - x.min()) / 2.0, rel=1e-9)


def test_na4_normalises_by_the_running_mean_variance():
    m4 = np.array([3.0, 48.0, 3.0 * 81])
    var = np.array([1.0, 4.0, 9.0])
    np.testing.assert_allclose(ensemble_from_moments(m4, var),
                               [3.0, 48.0 / 2.5 ** 2, 243.0 / (14 / 3) ** 2])
    rng = np.random.default_rng(5)
    same = rng.normal(size=(6, 20000))
    assert np.allclose(na4(same), 3.0, atol=0.15)            # constant variance: kurtosis
    grow = same * np.arange(1, 7)[:, None]                   # damage: variance grows
    assert np.all(np.diff(na4(grow)) > 0)
    assert fm4(same[0]) == pytest.approx(na4(same)[0])


# -- overall values and zones --------------------------------------------------------------

def test_band_rms_is_parseval_on_a_known_spectrum():
    fs, n = 10_000.0, 100_000                        # 0.1 Hz bins: every tone on a bin
    t = np.arange(n) / fs
    tones = [(5.0, 0.2), (50.0, 1.0), (400.0, 3.0), (1500.0, 2.0), (4000.0, 5.0)]
    x = sum(a * np.sin(2 * np.pi * f * t + 0.3) for f, a in tones)
    for band in [(0.1, 10.0), (10.0, 1000.0), (10.0, 2000.0), (10.0, 5000.0)]:
        inside = [(f, a) for f, a in tones if band[0] <= f <= band[1]]
        acc = np.sqrt(sum(a * a / 2 for _, a in inside))
        vel = 1e3 * np.sqrt(sum((a / (2 * np.pi * f)) ** 2 / 2 for f, a in inside))
        assert band_rms(x, fs, band) == pytest.approx(acc, rel=1e-9)
        assert band_rms(x, fs, band, quantity="velocity") == pytest.approx(vel, rel=1e-9)
    assert band_rms(x / 9.80665, fs, (10, 1000), unit="g") == pytest.approx(band_rms(x, fs, (10, 1000)), rel=1e-12)


def test_zone_verdicts_at_and_around_each_boundary():
    for comp in ("gearbox", "generator", "rotor_bearing", "nacelle_tower"):
        for z in zone_table(comp):
            bc, cd = z["bc"], z["cd"]
            assert zone_of(bc * (1 - 1e-9), bc, cd) == "A/B"
            assert zone_of(bc, bc, cd) == "C"                 # at a boundary: the upper zone
            assert zone_of(cd * (1 - 1e-9), bc, cd) == "C"
            assert zone_of(cd, bc, cd) == "D"
            assert zone_of(10 * cd, bc, cd) == "D"
    # a gearbox tone at 100 Hz whose 10-2000 Hz RMS is 7.5 m/s^2 +- 1 %: A/B, then C; 12: D
    fs, n = 10_000.0, 20_000
    t = np.arange(n) / fs
    for rms_value, zone in [(7.5 * 0.99, "A/B"), (7.5 * 1.01, "C"), (12.0 * 0.99, "C"), (12.0 * 1.01, "D")]:
        x = rms_value * np.sqrt(2) * np.sin(2 * np.pi * 100 * t)
        rows = overall_values(x, fs, "gearbox")
        r = next(r for r in rows if r["indicator"] == "acceleration_rms" and r["band_hz"] == [10.0, 2000.0])
        assert r["value"] == pytest.approx(rms_value, rel=1e-9)
        assert r["zone"] == zone
        v = next(r for r in rows if r["indicator"] == "velocity_rms")
        # hand computation: v = a / (2 pi f) in mm/s: 11.9 mm/s at 7.5 m/s^2 -> above C/D 5.6
        assert v["value"] == pytest.approx(1e3 * rms_value / (2 * np.pi * 100), rel=1e-9)
        assert v["zone"] == "D"
    # every boundary can be overridden
    x = 7.5 * 1.01 * np.sqrt(2) * np.sin(2 * np.pi * 100 * t)
    rows = overall_values(x, fs, "gearbox", boundaries={"acceleration_10-2000": {"bc": 8.0, "cd": 20.0}})
    r = next(r for r in rows if r["band_hz"] == [10.0, 2000.0])
    assert (r["zone"], r["boundaries"], r["overridden"]) == ("A/B", {"bc": 8.0, "cd": 20.0}, True)
    with pytest.raises(InputError, match="boundaries"):
        overall_values(x, fs, "gearbox", boundaries={"velocity_1-2": {"bc": 1.0}})
    with pytest.raises(InputError, match="bc < cd"):
        zone_table("gearbox", {"velocity_10-1000": {"bc": 9.0}})
    with pytest.raises(InputError, match="component"):
        zone_table("hub")


def test_cubic_resampling_is_exact_for_quadratics_and_meshes_come_from_the_teeth():
    from cmtools.drivetrain import load_drivetrain
    from cmtools.indicators import shaft_meshes
    from cmtools.indicators._angle import cubic_at

    k = np.arange(50, dtype=float)
    u = np.linspace(1.0, 47.5, 301)
    # Keys' a = -1/2 kernel reproduces polynomials up to degree 2 exactly (Keys 1981)
    np.testing.assert_allclose(cubic_at(3 - 2 * k + 0.25 * k ** 2, u), 3 - 2 * u + 0.25 * u ** 2,
                               rtol=0, atol=1e-10)
    # 2 MW preset: ring 96 on the carrier (rotor), gear 97 on shaft1 (the sun's order is not
    # whole), pinion 23 and gear 103 on shaft2, pinion 21 on shaft3
    assert shaft_meshes(load_drivetrain("zhang2017-2mw")) == {
        "rotor": {"stage1.mesh": 96}, "shaft1": {"stage2.mesh": 97},
        "shaft2": {"stage2.mesh": 23, "stage3.mesh": 103}, "shaft3": {"stage3.mesh": 21}}


def test_zone_component_from_sensor_metadata_or_the_channel_name():
    from cmtools.indicators import channel_component
    from cmtools.records import Channel, Record

    x = np.zeros(64)
    names = ["hss_bearing/acceleration/radial", "generator_de/acceleration/radial",
             "main_bearing/acceleration/vertical", "tower/acceleration/x", "rig/acceleration"]
    rec = Record([Channel(n, x) for n in names], 100.0,
                 metadata={"sensors": [{"channel": "rig/acceleration", "component": "nacelle"}]})
    got = [channel_component(rec, n) for n in names]
    assert got == ["gearbox", "generator", "rotor_bearing", "nacelle_tower", "nacelle_tower"]
    assert channel_component(rec, names[0], "generator") == "generator"
    with pytest.raises(InputError, match="component"):
        channel_component(rec, names[0], "hub")
