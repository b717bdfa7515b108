"""Varying speed (issue 12, item 3): the integrator with mesh phases from a shaft angle,
and a run-up of srikanth2016 through its operating range."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy import signal

from cmtools.analysis.orders import speed_from_tacho
from cmtools.errors import InputError
from cmtools.screening import campbell
from cmtools.simulation import (Excitation, Output, integrate, ramp_profile, simulate,
                                step_profile)
from cmtools.simulation._example import example_system
from cmtools.simulation._kernel import HAVE_NUMBA
from cmtools.simulation.speed import reference_revolutions

ENGINES = ["numpy"] + (["numba"] if HAVE_NUMBA else [])
F_REF = 0.3                          # reference (rotor) rotation at which meshes are given, Hz


def _run(h, n_steps, profile, engine="numpy", smooth=False, meshes_n=4):
    M, C, K, meshes = example_system(2)
    if smooth:                        # Fourier waveforms: the solution is smooth in time
        meshes = [dataclasses.replace(m, stiffness=m.stiffness.truncated(3)) for m in meshes]
    n = M.shape[0]
    t = np.arange(n_steps + 1) * h
    rev = reference_revolutions(profile.time_s, profile.speed_rpm, t)
    rate = profile.at(t) / 60.0
    B = np.zeros((n, 3))
    B[0, 0] = 1.0
    L = np.stack([1e3 * np.sin(2 * np.pi * 3.0 * t), rev, rate], axis=1)
    outs = [Output.of("x5", "displacement", 5), Output.of("f0", "mesh_force", 0),
            Output.of("k3", "mesh_stiffness", 3)]
    r = integrate(M, C, K, dt_s=h, n_steps=n_steps, meshes=meshes[:meshes_n], load_vectors=B,
                  load_samples=L, load_fs_hz=1.0 / h, outputs=outs, engine=engine,
                  angle_load=(1, 2), reference_hz=F_REF)
    return r


def test_constant_speed_through_the_angle_equals_the_time_path():
    # the reference angle of a constant 18 rpm is 0.3 t revolutions: same mesh phases
    M, C, K, meshes = example_system(2)
    h, ns = 1 / 40000, 4000
    prof = ramp_profile(18.0, 18.0, 1.0)
    a = _run(h, ns, prof)
    n = M.shape[0]
    t = np.arange(ns + 1) * h
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    b = integrate(M, C, K, dt_s=h, n_steps=ns, meshes=meshes, load_vectors=B,
                  load_samples=1e3 * np.sin(2 * np.pi * 3.0 * t), load_fs_hz=1.0 / h,
                  outputs=[Output.of("x5", "displacement", 5),
                           Output.of("f0", "mesh_force", 0),
                           Output.of("k3", "mesh_stiffness", 3)], engine="numpy")
    for nm in ("x5", "f0", "k3"):
        scale = np.max(np.abs(b[nm]))
        assert np.max(np.abs(a[nm] - b[nm])) < 1e-9 * scale, nm


@pytest.mark.parametrize("engine", ENGINES)
def test_varying_speed_converges_at_second_order(engine):
    # a fast run-up (rotor 12 -> 24 rpm in 0.1 s: mesh frequencies double), smooth meshes;
    # successive differences of the solutions at h, h/2, h/4, h/8 fall as h^2
    prof = ramp_profile(12.0, 24.0, 0.1)
    H, T = 1 / 20000, 0.1
    xs = []
    for k in (1, 2, 4, 8):
        h = H / k
        xs.append(_run(h, int(round(T / h)), prof, engine, smooth=True)["x5"][::k])
    m = min(x.size for x in xs)
    d = [np.max(np.abs(xs[i][:m] - xs[i + 1][:m])) for i in range(3)]
    slopes = np.log2(np.array(d[:-1]) / np.array(d[1:]))
    assert slopes == pytest.approx([2.0, 2.0], abs=0.1)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")
def test_varying_speed_numba_equals_numpy():
    prof = ramp_profile(12.0, 24.0, 0.05)
    a = _run(1 / 40000, 2000, prof, "numpy")
    b = _run(1 / 40000, 2000, prof, "numba")
    for nm in ("x5", "f0", "k3"):
        assert np.max(np.abs(a[nm] - b[nm])) < 1e-8 * np.max(np.abs(a[nm])), nm


def test_reference_revolutions_is_the_exact_integral():
    prof = step_profile([0.0, 2.0], [15.0, 18.0], ramp_s=1.0)
    t = np.array([0.0, 1.0, 2.0, 2.5, 3.0, 5.0])
    # 15 rpm = 0.25 rev/s for 2 s, then a linear ramp to 0.3 rev/s over 1 s, then 0.3
    want = np.array([0.0, 0.25, 0.5, 0.5 + 0.5 * (0.25 + 0.275) / 2, 0.5 + 0.275,
                     0.5 + 0.275 + 0.6])
    np.testing.assert_allclose(reference_revolutions(prof.time_s, prof.speed_rpm, t), want,
                               rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def run_up():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prof = ramp_profile(15.0, 20.0, 20.0)
        return prof, simulate("srikanth2016", 20.0, 2048.0, 1, speed_profile=prof)


def test_run_up_speed_and_tacho_follow_the_profile(run_up):
    prof, rec = run_up
    t = rec.time_s()
    want = prof.at(t)
    sp = rec.channel("rotor/speed").data
    assert np.max(np.abs(sp - want) / want) < 1e-3
    tach = speed_from_tacho(rec.channel("rotor/pulse").data, rec.fs_hz)
    assert np.max(np.abs(tach.speed_rpm / prof.at(tach.time_s) - 1.0)) < 1e-3
    # the generator's speed is the gear ratio times the profile plus its torsional
    # vibration (the 1.85 Hz drivetrain mode under the Table 1 gust): its 1 s averages
    # follow the profile within 2.5 % (the gust swings them by 1.7 %; 1.8 % at a constant
    # 18 rpm with the same wind)
    g = rec.channel("generator/speed").data
    ratio = abs(rec.metadata["simulator"]["gear_ratio_signed"])
    k = int(rec.fs_hz)
    avg = np.convolve(g, np.ones(k) / k, mode="valid")
    ref = np.convolve(ratio * want, np.ones(k) / k, mode="valid")
    assert np.max(np.abs(avg / ref - 1.0)) < 2.5e-2


def test_run_up_crossings_are_campbells_and_the_record_resonates_there(run_up):
    prof, rec = run_up
    rows = rec.metadata["speed_profile"]["crossings"]
    camp = campbell("srikanth2016", speed_range_rpm=(15.0, 20.0)).to_frame()
    for r in rows:
        hit = camp[(camp["excitation"] == r["excitation"])
                   & np.isclose(camp["natural_frequency_hz"], r["natural_frequency_hz"],
                                rtol=1e-9)]
        assert len(hit) == 1, r
        assert r["crossing_speed_rpm"] == pytest.approx(
            float(hit["crossing_speed_rpm"].iloc[0]), rel=1e-9)
    # the order line's amplitude, tracked through the run-up in the body the mode moves
    # most, peaks at the crossing (5 % damping: the peak of |H| is 0.25 % below f_n; the
    # 1 % tolerance is the tracking's 0.125 s hop over a 0.25 rpm/s ramp plus that)
    checks = {("stage1.mesh.2x", 55.4): "gear2/angular_acceleration",
              ("stage3.mesh.2x", 707.7): "sun/angular_acceleration"}
    found = 0
    for r in rows:
        key = (r["excitation"], round(r["natural_frequency_hz"], 1))
        if key not in checks:
            continue
        x = rec.channel(checks[key]).data
        f, tt, Z = signal.stft(x, rec.fs_hz, nperseg=2048, noverlap=1792)
        fm = r["slope_hz_per_rpm"] * prof.at(tt)
        amp = np.array([np.abs(Z[np.argmin(np.abs(f - fm[i])), i]) for i in range(tt.size)])
        sel = (tt > 0.6) & (tt < 19.4)
        peak_rpm = float(prof.at(tt[np.argmax(np.where(sel, amp, 0.0))]))
        assert peak_rpm == pytest.approx(r["crossing_speed_rpm"], rel=0.01), key
        found += 1
    assert found == 2


def test_speed_profile_input_checks():
    prof = ramp_profile(15.0, 20.0, 1.0)
    with pytest.raises(InputError, match="speed_rpm"):
        simulate("srikanth2016", 1.0, 1000.0, 1, speed_profile=prof, speed_rpm=18.0)
    with pytest.raises(InputError, match="generator"):
        simulate("srikanth2016", 1.0, 1000.0, 1, speed_profile=prof, generator="slip")
    with pytest.raises(InputError, match="stop_rpm"):
        ramp_profile(15.0, -1.0, 1.0)
    _ = Excitation
