"""End to end: seed 003 drivetrain under Table 1 wind -> record with ground truth."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy import signal

from cmtools.errors import InputError
from cmtools.simulation import SimulationWarning, simulate
from cmtools.wind import WindSpec

FS = 1000.0
MESH_HZ = {"stage1": 25.2, "stage2": 83.836, "stage3": 326.52}   # Table 2 / kinematics


def _spectrum(x, fs):
    x = np.asarray(x) - np.mean(x)
    X = np.abs(np.fft.rfft(x * np.hanning(x.size))) * 4 / x.size
    return np.fft.rfftfreq(x.size, 1 / fs), X


def _top_peaks(x, fs, f_min, k=5):
    f, X = _spectrum(x, fs)
    p, _ = signal.find_peaks(X)
    p = p[f[p] > f_min]
    p = p[np.argsort(X[p])[::-1][:k]]
    return f[p], X[p]


def _line(x, fs, f0):
    f, X = _spectrum(x, fs)
    band = np.abs(f - f0) <= 2 * (f[1] - f[0])
    i = np.argmax(np.where(band, X, 0))
    return f[i], X[i]


@pytest.fixture(scope="module")
def record():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SimulationWarning)
        return simulate("srikanth2016", 10.0, FS, seed=1)


def test_mesh_frequencies_in_internal_torque_and_dte(record):
    # stages 1 and 3: the mesh frequency is among the five largest peaks above 10 Hz of the
    # internal resistive torque, within 1 % of the kinematic value
    for ch, stage in (("stage1.sun_planet1/internal_torque", "stage1"),
                      ("stage1.ring_planet1/internal_torque", "stage1"),
                      ("stage3.mesh/internal_torque", "stage3")):
        f, _ = _top_peaks(record.channel(ch).data, FS, 10.0)
        assert np.any(np.abs(f - MESH_HZ[stage]) <= 0.01 * MESH_HZ[stage]), (ch, f)
    # stage 2 (Kg12 = 2.02e9 N/m, local mesh mode ~ 707 Hz): at 83.8 Hz the mesh is
    # quasi-static, its force follows the transmitted torque and the stiffness variation
    # shows in the transmission error instead (largest peak) -- not in k(t) * DTE
    f, _ = _top_peaks(record.channel("stage2.mesh/transmission_error").data, FS, 10.0)
    assert abs(f[0] - MESH_HZ["stage2"]) <= 0.01 * MESH_HZ["stage2"]
    f, _ = _top_peaks(record.channel("stage2.mesh/internal_torque").data, FS, 10.0)
    assert np.any(np.abs(f - MESH_HZ["stage3"]) <= 3.3)        # gear2 carries the stage-3 mesh


def test_stage2_mesh_line_cancels_in_the_quasi_static_mesh_force(record):
    """Why 83.8 Hz is not among the top five of the stage-2 internal torque: split
    k(t) DTE r_b into the mean-stiffness part k_mean DTE r_b and the parametric part
    (k(t) - k_mean) DTE r_b. Each has 83.8 Hz as its largest peak above 10 Hz (22 800 and
    22 600 N m in the 10 s record), in antiphase: below the mesh's local mode the force
    follows the transmitted torque, so the total keeps 183 N m of them (0.8 %)."""
    T = record.channel("stage2.mesh/internal_torque").data
    e = record.channel("stage2.mesh/transmission_error").data
    k_r = np.mean(T) / np.mean(e)                 # k_mean r_b, N m per m of DTE
    mean_part, parametric = k_r * e, T - k_r * e
    lines = []
    for x in (mean_part, parametric, T):
        f, A = _top_peaks(x, FS, 10.0, k=1)
        lines.append(_line(x, FS, MESH_HZ["stage2"])[1])
        if x is not T:
            assert abs(f[0] - MESH_HZ["stage2"]) <= 0.01 * MESH_HZ["stage2"]
    print("stage 2 at 83.8 Hz: mean-stiffness part, parametric part, total (N m):",
          [f"{v:.4g}" for v in lines])
    assert lines[1] == pytest.approx(lines[0], rel=0.05)
    assert lines[2] < 0.02 * lines[0]


def test_gear3_vibration_largest_peak(record):
    # seed 003 finds the largest gear3 peak below 10 Hz (5.127 Hz, near its 4.7 Hz mode).
    # Table 2 has no mode between 2 and 55 Hz (reference README D), so this model puts the
    # largest peak at the stage-3 mesh; the low-frequency peak is reported for comparison.
    x = record.channel("gear3/angular_acceleration").data
    f, A = _top_peaks(x, FS, 0.05, k=1)
    f_all, X = _spectrum(x, FS)
    p, _ = signal.find_peaks(X)
    p = p[(f_all[p] > 0.05) & (f_all[p] < 10.0)]
    i_low = p[np.argmax(X[p])]
    ratio = X[i_low] / A[0]
    print(f"gear3: largest peak {f[0]:.2f} Hz; largest below 10 Hz {f_all[i_low]:.3f} Hz, "
          f"{ratio:.2e} of it")
    assert abs(f[0] - MESH_HZ["stage3"]) <= 0.01 * MESH_HZ["stage3"]
    assert ratio < 1e-2          # the paper's finding (largest peak < 10 Hz) is not reproduced


def test_ground_truth_lists_the_excited_lines(record):
    gt = record.ground_truth.set_index("name")
    for stage, f in MESH_HZ.items():
        assert gt.loc[f"{stage}.mesh.1x", "frequency_hz"] == pytest.approx(f, rel=1e-4)
    assert gt.loc["rotor.3p", "frequency_hz"] == pytest.approx(0.9)
    assert gt.loc["wind.gust", "frequency_hz"] == pytest.approx(0.2)
    assert gt.loc["mode1", "frequency_hz"] == pytest.approx(1.853, abs=1e-3)  # README D: 1.863 (LoA, 8 DOF)
    # 3rd harmonic of the stage-3 mesh (979.6 Hz) is above the 500 Hz Nyquist frequency
    assert not gt.loc["stage3.mesh.3x", "below_nyquist"]
    assert gt.loc["stage3.mesh.1x", "below_nyquist"] and gt.loc["stage3.mesh.1x", "in_passband"]
    # rectangular stiffness: |k_h| / |k_1| = |sin(pi h d)| / (h |sin(pi d)|), d = eps - 1;
    # stage 2 (eps 1.6616) nearly lacks its 3x (closed form 0.018), listed with that amplitude
    d = 1.6616 - 1.0
    rel3 = abs(np.sin(3 * np.pi * d)) / (3 * abs(np.sin(np.pi * d)))
    assert gt.loc["stage2.mesh.3x", "amplitude"] == pytest.approx(rel3, rel=1e-9)
    assert gt.loc["stage2.mesh.3x", "amplitude"] < 0.05 < gt.loc["stage2.mesh.2x", "amplitude"]
    # harmonics up to 20x are listed (19 x 25.2 Hz is below the 500 Hz Nyquist frequency);
    # the table holds the inputs only: no intermodulation products enumerated
    assert gt.loc["stage1.mesh.19x", "below_nyquist"]
    assert "intermodulation" not in set(gt["kind"]) and len(gt) <= 300
    assert record.metadata["source"] == "simulated" and record.metadata["seed"] == 1
    names = {r["name"] for r in record.metadata["kinematics"]}
    assert "stage3.mesh.1x" in names


def test_torque_balance_and_speeds(record):
    md = record.metadata["simulator"]
    G = md["gear_ratio_signed"]
    t_r = record.channel("rotor/torque").data
    t_g = record.channel("generator/torque").data
    # T_G = T_R / G (seed 003 eq 19): the mean shaft torque balances the mean rotor torque
    assert t_g.mean() == pytest.approx(t_r.mean() / abs(G), rel=0.01)
    # Fig. 5d / Fig. 15 scales: aerodynamic torque ~1e6 N m, output torque ~1e4 N m
    assert 4e5 < t_r.max() < 2e6 and 5e3 < t_g.mean() < 5e4
    assert record.channel("rotor/speed").data.mean() == pytest.approx(18.0, rel=1e-4)
    # the soft stage-3 mesh winds up as the ramp raises the torque: the generator lags by
    # about 0.7 rad over the 10 s, so its mean speed is 0.1 % below the nominal
    assert record.channel("generator/speed").data.mean() == pytest.approx(18.0 * abs(G), rel=5e-3)
    assert md["fs_internal_hz"] == pytest.approx(80000.0)


def test_same_seed_same_record_bits_different_seed_differs():
    kw = dict(duration_s=1.0, fs_hz=FS)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SimulationWarning)
        a = simulate("srikanth2016", seed=3, **kw)
        b = simulate("srikanth2016", seed=3, **kw)
        c = simulate("srikanth2016", seed=4, **kw)
    for name in ("gear3/angular_acceleration", "wind/wind_speed", "stage3.mesh/internal_torque"):
        assert np.array_equal(a.channel(name).data, b.channel(name).data)
        assert not np.array_equal(a.channel(name).data, c.channel(name).data)


def test_peaks_within_1_percent_of_converged_reference():
    # default step (80 kHz) against a 4x finer run: line frequencies and amplitudes
    wind = WindSpec.srikanth2016()
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SimulationWarning)
        for label, dt_s in (("default", None), ("reference", 1 / 320000), ("coarse", 1 / 20000)):
            runs[label] = simulate("srikanth2016", 2.0, FS, 2, wind=wind, dt_s=dt_s)
    checks = (("stage1.sun_planet1/internal_torque", 25.2),
              ("stage3.mesh/internal_torque", 326.52),
              ("stage2.mesh/transmission_error", 83.836),
              ("gear3/angular_acceleration", 326.52))
    errs = {}
    for ch, f0 in checks:
        fr, ar = _line(runs["reference"].channel(ch).data, FS, f0)
        fd, ad = _line(runs["default"].channel(ch).data, FS, f0)
        _, ac = _line(runs["coarse"].channel(ch).data, FS, f0)
        assert fd == fr
        assert ad == pytest.approx(ar, rel=0.01), ch
        errs[ch] = (abs(ad / ar - 1), abs(ac / ar - 1))
    print({k: f"80 kHz {v[0]:.2e}, 20 kHz {v[1]:.2e}" for k, v in errs.items()})


def test_bad_input_rejected_before_work():
    with pytest.raises(InputError, match="duration_s"):
        simulate("srikanth2016", 0.0, FS, 1)
    with pytest.raises(InputError, match="fs_hz"):
        simulate("srikanth2016", 1.0, -5.0, 1)
    with pytest.raises(InputError, match="first-stage mesh frequency"):
        simulate("srikanth2016", 1.0, 40.0, 1)
    with pytest.raises(InputError, match="turbulence_intensity"):
        simulate("srikanth2016", 1.0, FS, 1, wind=WindSpec.srikanth2016(turbulence_intensity=1.2))
    from cmtools.drivetrain import load_drivetrain

    dt = load_drivetrain("srikanth2016")
    st = list(dt.stages)
    st[1] = dataclasses.replace(st[1], mesh_stiffness_n_per_m=None)
    bad = dataclasses.replace(dt, stages=tuple(st),
                              rotor=dataclasses.replace(dt.rotor, radius_m=None))
    with pytest.raises(InputError) as err:
        simulate(bad, 1.0, FS, 1)
    msg = str(err.value)
    assert "mesh_stiffness" in msg and "rotor.radius_m" in msg and "\n" not in msg


def test_lines_above_nyquist_warn_and_are_marked():
    with pytest.warns(SimulationWarning, match="Nyquist"):
        rec = simulate("srikanth2016", 0.5, 120.0, 1)
    gt = rec.ground_truth.set_index("name")
    assert gt.loc["stage1.mesh.1x", "below_nyquist"]
    assert not gt.loc["stage2.mesh.1x", "below_nyquist"]
    assert rec.n_samples == 60


def test_cli_writes_record_and_interrupt_leaves_no_file(tmp_path, monkeypatch):
    from cmtools.cli import main
    from cmtools.records import Record

    out = tmp_path / "r.h5"
    assert main(["simulate", "--drivetrain", "srikanth2016", "--duration", "0.5", "--fs",
                 "1000", "--seed", "1", "--quiet", "-o", str(out)]) == 0
    rec = Record.load(out)
    assert rec.n_samples == 500 and rec.ground_truth is not None
    assert "stage3.mesh/internal_torque" in rec.names

    import cmtools.simulation._simulate as sim

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sim, "integrate", boom)
    out2 = tmp_path / "r2.h5"
    assert main(["simulate", "--drivetrain", "srikanth2016", "--duration", "0.5",
                 "-o", str(out2)]) == 130
    assert not out2.exists() and list(tmp_path.iterdir()) == [out]
    assert main(["simulate", "--drivetrain", "srikanth2016", "--fs", "30", "-o",
                 str(out2)]) == 2


def test_slip_generator_speed_follows_torque():
    # linear torque-speed characteristic: after the ramp (+4 m/s, held) the generator runs
    # faster by rated_slip * (T_end / T_0 - 1) of its nominal speed (time constant ~2 s)
    from cmtools.wind import aero_torque

    wind = WindSpec.srikanth2016(turbulence_intensity=0.0, gust_amplitude_m_s=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SimulationWarning)
        rec = simulate("srikanth2016", 20.0, 200.0, 1, wind=wind, generator="slip",
                       rated_slip=0.01, mesh_waveform="constant")
    t0, t1 = (aero_torque(u, 18.0, radius_m=28.0).torque_n_m for u in (6.0, 10.0))
    sp = rec.channel("generator/speed").data
    nominal = 18.0 * abs(rec.metadata["simulator"]["gear_ratio_signed"])
    assert sp[:100].mean() == pytest.approx(nominal, rel=1e-6)      # before the ramp
    assert sp[-200:].mean() / nominal - 1 == pytest.approx(0.01 * (t1 / t0 - 1), rel=0.05)
    tg = rec.channel("generator/torque").data
    assert tg[-200:].mean() == pytest.approx(t1 / abs(rec.metadata["simulator"]["gear_ratio_signed"]),
                                             rel=0.02)


def test_seed003_model_engines_equal_dense_reference():
    # the lumped-planet model has three identical ring-planet mesh vectors (rank-deficient
    # Woodbury basis): the pivoted small solve must still match a full solve every step
    from cmtools.drivetrain import load_drivetrain
    from cmtools.dynamics import torsional_lateral_model
    from cmtools.simulation import (Output, TimeVaryingMesh, integrate, newmark_dense,
                                    rectangular_mesh_stiffness)
    from cmtools.simulation._kernel import HAVE_NUMBA

    model = torsional_lateral_model(load_drivetrain("srikanth2016"))
    V, _ = model.mesh_vectors()
    assert np.linalg.matrix_rank(V) < V.shape[1]
    f = {1: 25.2, 2: 83.836, 3: 326.52}
    meshes = [TimeVaryingMesh(s.line_of_action, rectangular_mesh_stiffness(
        s.stiffness, s.contact_ratio, 1.5), f[s.stage], 0.1 * j)
        for j, s in enumerate(model.meshes)]
    n, N, h = model.n_dof, 2000, 1 / 80000
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    kw = dict(dt_s=h, n_steps=N, meshes=meshes, load_vectors=B,
              load_samples=np.array([[1e5], [3e5]]), load_fs_hz=20.0)
    X, V_, A = newmark_dense(model.M, model.C, model.K, **kw)
    outs = [Output.of(f"a{i}", "acceleration", i) for i in range(n)]
    for engine in ["numpy"] + (["numba"] if HAVE_NUMBA else []):
        r = integrate(model.M, model.C, model.K, outputs=outs, engine=engine, **kw)
        err = np.abs(r.data - A).max(axis=0) / np.abs(A).max(axis=0)
        assert err.max() < 1e-9, engine


def test_individual_planets_carry_parker_lin_phases():
    from cmtools.drivetrain import load_drivetrain

    dt = load_drivetrain("srikanth2016")
    st = dt.stages[0]
    theta = np.radians(st.planet_angles_deg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SimulationWarning)
        rec = simulate(dt, 0.2, FS, 1, planets="individual")
    assert rec.metadata["simulator"]["n_dof"] > 18            # each planet its own DOFs
    delays = {m["name"]: m["delay_cycles"] for m in rec.metadata["simulator"]["meshes"]}
    for i in range(st.planets):
        assert delays[f"stage1.sun_planet{i + 1}"] == pytest.approx(
            np.mod(st.sun * theta[i] / (2 * np.pi), 1.0), abs=1e-9)
        assert delays[f"stage1.ring_planet{i + 1}"] == pytest.approx(
            np.mod(st.ring * theta[i] / (2 * np.pi), 1.0), abs=1e-9)
    assert len(set(round(delays[f"stage1.sun_planet{i + 1}"], 6) for i in range(3))) == 3
