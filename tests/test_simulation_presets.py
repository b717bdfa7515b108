"""Simulatable presets (issue 12): zhang2017-2mw's dynamic parameters against seeds 002/004,
rolling-bearing geometry and bearing faults on the presets, generator-torque-controlled
run-up and coast-down (closed forms), planets passing the fixed ring sensor on a record.

Costs (measured, 2 shared cores; 6 s for the file after imports): modes, kinematics and
ground truths < 0.1 s each; zhang2017 records 2 x 0.5 s (1.2 s) + CLI 0.25 s (0.4 s);
torque control, 3 srikanth2016 runs of 1-2 s (0.2-0.3 s each); planet-pass record 103 s
at 240 Hz with a 9.6 kHz step (2.3 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from cmtools.cli import main
from cmtools.drivetrain import load_drivetrain
from cmtools.dynamics import torsional_lateral_model
from cmtools.errors import InputError
from cmtools.kinematics import frequency_table, shaft_speeds
from cmtools.simulation import (Sensor, TorqueSchedule, ground_truth, simulate, torque_ramp)
from cmtools.simulation._loads import planet_angles_rad
from cmtools.simulation.sensors import housing_response, planet_pass_coefficients
from cmtools.wind import WindSpec

STEADY = WindSpec.srikanth2016(turbulence_intensity=0.0, ramp_amplitude_m_s=0.0,
                               gust_amplitude_m_s=0.0)


def _elastic_modes(model):
    w2, vecs = scipy.linalg.eigh(model.K, model.M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    keep = f > 1e-6 * f.max()
    return f[keep], vecs[:, keep]


# ------------------------------------------------------------------ zhang2017-2mw vs papers
def test_zhang2017_parameters_reproduce_the_papers_stiffness_and_inertia(reference):
    """The inputs taken from seed 002: the hub stiffness with the generator held equals
    Eqs. (6)-(7)'s k from k_b and k_d, and rotor and generator give Eq. (8)'s I (both to the
    3 significant digits the preset's values are rounded to)."""
    gl = reference("seed002_zhang2017")["gl2010_fundamental_frequency_check"]
    k_b, k_d, i_paper = gl["k_b"]["value"], gl["k_d"]["value"], gl["I"]["value"]
    k_paper = 1.0 / (1.0 / (3 * k_b) + 1.0 / k_d)                  # 1.2017e8 N m/rad
    dt = load_drivetrain("zhang2017-2mw")
    held = torsional_lateral_model(dt, generator_clamped=True)
    i = held.dofs.index("rotor.rotation")
    k_hub = 1.0 / np.linalg.solve(held.K, np.eye(held.K.shape[0])[i])[i]
    assert k_hub == pytest.approx(k_paper, rel=1e-3)
    jr, jg_u2 = dt.rotor.inertia_kg_m2, dt.generator.inertia_kg_m2 * dt.ratio**2
    assert jr * jg_u2 / (jr + jg_u2) == pytest.approx(i_paper, rel=1e-3)
    # the coupling stiffness is seed 002's 7.5e6 N m/rad
    assert dt.shaft("generator").stiffness_nm_per_rad == \
        reference("seed002_zhang2017")["coupling"]["torsional_stiffness"]["value"]


def test_zhang2017_mean_model_modes_against_the_papers(reference):
    """First elastic mode against every first natural frequency the papers give, with the
    criterion seed 002 itself applies to a simplified model (GL2010: within 5 %).

    Measured (torsional-lateral, planets lumped): 1.700 Hz against 1.64 (seed 002 SIMPACK,
    +3.7 %), 1.72 (seed 004 SIMPACK, -1.2 %), 1.709 (seed 004 start-up torque test, -0.5 %)
    and the GL2010 two-mass value 1.7275 (-1.6 %: GL neglects the gearbox inertia). Its
    kinetic energy is in the rotor (blades) and the generator, as seed 004 Fig. 8 says.
    Higher modes, for the record (not asserted: the papers' lists are dense, a 10 % match
    with some entry would be chance): 105.7, 133.2, 197.1, 214.6, 309.5, 347.3, 462.7, 580.6,
    702.6, 934.1, 1246 (x2), 1257, 1267, 2135, 3105 Hz against seed 002 Table 7 (113.6, 149.6,
    242.1, 294.05, 359.15, 507.9, 648.8, 737.3, 1058.2 ... 1968.1) and seed 004 Table 4
    (184.1, 224.3, 319.5, 405.2, 670.5, 1028.3 ... 1621.7). Between 2 and 100 Hz the model
    has no mode, as seed 004 (nothing between 9.1 and 184.1 Hz); seed 002's 2.08-79.1 Hz
    modes are blades, tower and flexible supports, which a lumped drivetrain lacks.
    """
    z = reference("seed002_zhang2017")
    zhu = reference("seed004_zhu2015")
    papers = {"seed 002 SIMPACK": z["table_7_natural_frequencies"]["frequencies"][0],
              "seed 004 SIMPACK": zhu["table_4_natural_frequencies"]["frequencies"][0],
              "seed 004 test": zhu["experiment"]["measured_torsional_frequency"]["value"],
              "seed 002 GL2010": 1.7275}
    model = torsional_lateral_model(load_drivetrain("zhang2017-2mw"))
    f, vecs = _elastic_modes(model)
    for name, fp in papers.items():
        assert abs(f[0] - fp) / fp < 0.05, (name, f[0], fp)
    phi = vecs[:, 0]
    ke = phi * (model.M @ phi)
    share = {c: 0.0 for c in set(model.dof_components)}
    for c, e in zip(model.dof_components, ke):
        share[c] += e
    assert (share["rotor"] + share["generator"]) / ke.sum() > 0.9
    assert not np.any((f > 2.0) & (f < 100.0))
    assert f.max() < 2 * 1968.1                       # below twice the papers' highest mode


def test_zhang2017_screening_keeps_the_published_set_and_can_use_the_model():
    from cmtools.screening import model_modes

    dt = load_drivetrain("zhang2017-2mw")
    assert model_modes(dt).name == "zhang2017-table7"            # screening_default
    m = model_modes(dt, model="torsional-lateral")
    assert m.frequency_hz[1] == pytest.approx(1.70, abs=0.01)


# ------------------------------------------------------------------ zhang2017: records
@pytest.fixture(scope="module")
def zhang_pair():
    kw = dict(sensors="cms", speed_rpm=1790.0)
    healthy = simulate("zhang2017-2mw", 0.5, 5120.0, 3, faults=["outer_race:gear3:severity=0"],
                       **kw)
    faulty = simulate("zhang2017-2mw", 0.5, 5120.0, 3, faults=["outer_race:gear3"], **kw)
    return healthy, faulty


def test_zhang2017_simulates_with_sensors_and_a_bearing_fault(zhang_pair):
    healthy, faulty = zhang_pair
    row = faulty.metadata["faults"][0]
    assert row["geometry"]["source"].startswith("drivetrain bearing 'hss_de'")
    tab = frequency_table(load_drivetrain("zhang2017-2mw"), 1790.0)
    bpfo = float(tab.loc[tab.name == "hss_de.bpfo", "frequency_hz"].iloc[0])
    # the fault takes the shaft speed from the model's rigid-body mode, whose ratios equal
    # the teeth's to the 7 significant digits of the preset's radii
    assert row["defect_frequency_hz"] == pytest.approx(bpfo, rel=2e-6)
    # the impacts reach their own sensor (weight 1) more than the IMS bearing's (0.1)
    d = {s: np.sqrt(np.mean((faulty[s] - healthy[s]) ** 2)) for s in
         ("hss_bearing/acceleration/radial", "ims_bearing/acceleration/radial")}
    assert d["hss_bearing/acceleration/radial"] > 3 * d["ims_bearing/acceleration/radial"] > 0
    # only the sensors whose paths hold the gear3 bearing force change (no feedback on the
    # shaft dynamics): bodies, meshes and the main-bearing and ring sensors are bit-equal
    reached = ("hss_bearing", "ims_bearing", "generator_de")
    for name in healthy.names:
        if name.split("/")[0] not in reached:
            np.testing.assert_array_equal(healthy[name], faulty[name])


def test_zhang2017_cli_with_sensors_and_fault(tmp_path, capsys):
    from cmtools.records import Record

    out = tmp_path / "z.h5"
    assert main(["simulate", "-d", "zhang2017-2mw", "--duration", "0.25", "--fs", "5120",
                 "--sensors", "cms", "--fault", "inner_race:gear2", "--quiet",
                 "-o", str(out)]) == 0
    rec = Record.load(out)
    row = rec.metadata["faults"][0]
    assert row["geometry"]["source"].startswith("drivetrain bearing 'ims'")
    assert "ims_bearing/acceleration/radial" in rec.names


# ------------------------------------------------------------------ bearings on the presets
@pytest.mark.parametrize("preset", ["srikanth2016", "srikanth2016-geometric", "zhang2017-2mw"])
def test_bearing_lines_are_the_closed_forms(preset):
    dt = load_drivetrain(preset)
    speed = dt.operating.rated_rpm
    tab = frequency_table(dt, speed)
    hz = dict(zip(shaft_speeds(dt, speed)["shaft"], shaft_speeds(dt, speed)["frequency_hz"]))
    spin_rel = float(tab.loc[tab.name == "stage1.planet.spin_rel", "frequency_hz"].iloc[0])
    assert len(dt.bearings) >= 5
    for b in dt.bearings:
        fr = spin_rel if b.shaft == "stage1.planet" else abs(hz[dt.shaft(b.shaft).key])
        rho = b.element_diameter_mm / b.pitch_diameter_mm * math.cos(math.radians(
            b.contact_angle_deg))
        ftf = fr / 2 * ((1 - rho) if b.rotating_race == "inner" else (1 + rho))
        want = dict(bpfo=b.rolling_elements * fr / 2 * (1 - rho),
                    bpfi=b.rolling_elements * fr / 2 * (1 + rho), ftf=ftf,
                    bsf=b.pitch_diameter_mm / (2 * b.element_diameter_mm) * fr * (1 - rho**2))
        for defect, f in want.items():
            got = tab.loc[tab.name == f"{b.key}.{defect}", "frequency_hz"]
            assert len(got) == 1 and float(got.iloc[0]) == pytest.approx(f, rel=1e-12)


@pytest.mark.parametrize("preset", ["srikanth2016", "srikanth2016-geometric"])
def test_bearing_faults_take_the_preset_geometry(preset):
    """Outer race, inner race and rolling element on every member a CMS sensor sees: the
    fault's defect frequency (ground truth, no integration) is the kinematic line of the
    preset bearing of that member."""
    dt = load_drivetrain(preset)
    tab = frequency_table(dt, 18.0)
    line = dict(zip(tab.name, tab.frequency_hz))
    key = {b.member: b.key for b in dt.bearings if b.member}
    assert set(key) == {"sun", "gear1", "gear2", "gear3"}
    defect = {"outer_race": "bpfo", "inner_race": "bpfi", "rolling_element": "bsf"}
    faults = [f"{kind}:{m}" for m in sorted(key) for kind in defect]
    truth = ground_truth(preset, 1.0, 1000.0, 1, sensors="cms", faults=faults)
    rows = truth[truth.kind == "fault"].reset_index(drop=True)
    assert len(rows) == len(faults)
    for k, text in enumerate(faults):
        kind, member = text.split(":")
        assert rows.name[k] == f"fault{k + 1}.{kind}.{member}"
        # shaft speed from the model's rigid-body eigenvector: ~1e-10 (eigensolver)
        assert rows.frequency_hz[k] == pytest.approx(line[f"{key[member]}.{defect[kind]}"],
                                                     rel=1e-8)


def test_bearing_member_key_is_checked():
    from cmtools.drivetrain import parse_drivetrain

    raw = {"stages": [{"type": "parallel", "gear": 97, "pinion": 23}],
           "bearings": [{"name": "b", "shaft": "rotor", "rolling_elements": 9,
                         "element_diameter_mm": 8.0, "pitch_diameter_mm": 40.0,
                         "member": "Gear 1"}]}
    with pytest.raises(InputError, match=r"^bearings\[0\]\.member: must be a model body"):
        parse_drivetrain(raw)


# ------------------------------------------------------------------ generator-torque control
def _inertia_referred_to_rotor(dt, speed_rpm):
    """Sum of J (w / w_rotor)^2 from the description and the kinematics (no model)."""
    sp = shaft_speeds(dt, speed_rpm)
    q = {s: f / float(sp.frequency_hz.iloc[0]) for s, f in zip(sp.shaft, sp.frequency_hz)}
    tab = frequency_table(dt, speed_rpm)
    st1, st2, st3 = dt.stages
    spin = float(tab.loc[tab.name == "stage1.planet.spin", "frequency_hz"].iloc[0]) \
        / float(sp.frequency_hz.iloc[0])
    j = dt.rotor.inertia_kg_m2 + st1.inertia_kg_m2["carrier"]
    j += st1.planets * (st1.inertia_kg_m2["planet"] * spin**2
                        + st1.mass_kg["planet"] * st1.radius_m["carrier"] ** 2)
    j += (st1.inertia_kg_m2["sun"] + st2.inertia_kg_m2["gear"]) * q["shaft1"] ** 2
    j += (st2.inertia_kg_m2["pinion"] + st3.inertia_kg_m2["gear"]) * q["shaft2"] ** 2
    j += (st3.inertia_kg_m2["pinion"] + dt.generator.inertia_kg_m2) * q["shaft3"] ** 2
    return j


def _no_aero(lam, pitch_deg):
    return np.zeros_like(lam)


def test_constant_generator_torque_coast_down_is_net_torque_over_inertia():
    """No aerodynamic torque, constant generator torque T: the rotor decelerates at
    G T / J (J referred to the rotor, from the description), every knot exact to
    rounding (1e-10; the trapezoidal rule is exact for a constant torque); the record's
    speed channel (rigid speed + vibration) has that slope within 1e-4 (measured 1.1e-5:
    the elastic response to the mesh stiffness variation; static equilibrium at the start
    leaves no transient)."""
    dt = load_drivetrain("srikanth2016")
    t_g = 2000.0
    rec = simulate(dt, 2.0, 1000.0, 1, wind=STEADY, cp=_no_aero, speed_rpm=18.0,
                   generator_torque=torque_ramp(t_g, t_g, 2.0))
    sp = rec.metadata["speed_profile"]
    j = _inertia_referred_to_rotor(dt, 18.0)
    assert sp["inertia_referred_to_rotor_kg_m2"] == pytest.approx(j, rel=1e-9)
    g = dt.ratio
    slope = -g * t_g / j * 60 / (2 * np.pi)                      # rpm/s of the rotor
    tk, nk = np.asarray(sp["time_s"]), np.asarray(sp["speed_rpm"])
    np.testing.assert_allclose(nk, 18.0 + slope * tk, rtol=1e-10, atol=0)   # rounding
    fit = np.polyfit(rec.time_s(), rec["rotor/speed"], 1)[0]
    assert fit == pytest.approx(slope, rel=1e-4)


def test_generator_torque_ramp_gives_the_quadratic_speed():
    """Torque ramp a + b t against no aerodynamic torque: w(t) = w0 - G (a t + b t^2 / 2) / J
    at every knot (trapezoidal rule exact for a linear torque: 1e-10, rounding)."""
    dt = load_drivetrain("srikanth2016")
    a, b = 1000.0, 2000.0                                        # N m, N m/s
    sched = torque_ramp(a, a + b * 1.0, 1.0)
    j = _inertia_referred_to_rotor(dt, 18.0)
    truth_kw = dict(wind=STEADY, cp=_no_aero, speed_rpm=18.0, generator_torque=sched)
    rec = simulate(dt, 1.0, 1000.0, 1, **truth_kw)
    sp = rec.metadata["speed_profile"]
    t = np.asarray(sp["time_s"])
    tt = np.minimum(t, 1.0)
    ang = a * tt + b * tt**2 / 2 + (a + b) * (t - tt)             # held after the ramp
    want = 18.0 - dt.ratio * ang / j * 60 / (2 * np.pi)
    np.testing.assert_allclose(np.asarray(sp["speed_rpm"]), want, rtol=1e-10, atol=0)
    assert sp["generator_torque"]["torque_n_m"] == [a, a + b]


def test_free_run_up_energy_balance():
    """Zero generator torque, steady wind: the work of the aerodynamic torque (record
    channels rotor/torque x rotor/speed, trapezoid at the output rate) equals the kinetic
    energy gained, 1/2 J (w1^2 - w0^2). Tolerance 1e-4: the rigid speed is integrated at
    second order in the 0.04 s wind step while the torque changes by ~1e-3 of itself per
    step (the speed rises 1.6 %), the record's speed adds its small vibration, and the
    work is a trapezoid at 1 kHz; measured 2.2e-6 (16.000 -> 16.256 rpm)."""
    dt = load_drivetrain("srikanth2016")
    rec = simulate(dt, 2.0, 1000.0, 1, wind=STEADY, speed_rpm=16.0,
                   generator_torque=torque_ramp(0.0, 0.0, 2.0))
    j = rec.metadata["speed_profile"]["inertia_referred_to_rotor_kg_m2"]
    w = rec["rotor/speed"] * 2 * np.pi / 60
    work = np.trapezoid(rec["rotor/torque"] * w, rec.time_s())
    gained = 0.5 * j * (w[-1] ** 2 - w[0] ** 2)
    assert gained > 0 and work == pytest.approx(gained, rel=1e-4)
    assert rec["rotor/speed"][-1] > 16.0 and "rotor/pulse" in rec.names


def test_torque_schedule_and_cli_bad_input(tmp_path, capsys):
    with pytest.raises(InputError, match=r"^generator_torque\.time_s: must be increasing"):
        TorqueSchedule([0.0, 0.0], [1.0, 2.0])
    with pytest.raises(InputError, match=r"^duration_s: must be a positive number"):
        torque_ramp(0.0, 1.0, 0.0)
    from cmtools.simulation import ramp_profile
    with pytest.raises(InputError, match=r"^speed_profile: must be None with a generator"):
        simulate("srikanth2016", 1.0, 1000.0, 1, generator_torque=torque_ramp(0, 0, 1),
                 speed_profile=ramp_profile(15, 18, 1))
    with pytest.raises(InputError, match=r"^generator_torque: must keep the rotor turning"):
        simulate("srikanth2016", 1.0, 1000.0, 1, wind=STEADY, cp=_no_aero, speed_rpm=15.0,
                 generator_torque=torque_ramp(1e6, 1e6, 1.0))
    out = str(tmp_path / "x.h5")
    for args in (["--generator-torque", "0:x"], ["--generator-torque", "0:0:-1"],
                 ["--generator-torque", "0:0", "--ramp", "15:18"]):
        capsys.readouterr()
        assert main(["simulate", "-d", "srikanth2016", "--duration", "1", *args,
                     "-o", out]) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and "--generator-torque: must" in err


# ------------------------------------------------------------------ planets passing the ring
def test_planet_fault_at_the_ring_sensor_is_the_window_series_of_the_planet_forces():
    """A pitting fault on planet 1 (lumped planets, constant mean mesh stiffness, steady
    wind: the fault is the only vibration source). A ring sensor that sees the three
    ring-planet forces F_p through the distance weighting w (Hann, half-width 120 deg) has,
    in closed form, the spectrum

        S(f) = H(f) sum_p sum_j c_j exp(i j (psi_p - theta_s)) F_p(f - j f_c)

    (c_j the window's Fourier coefficients, psi_p the planet positions, theta_s = 50 deg the
    sensor's, f_c = 0.3 Hz the
    carrier rate, H the housing accelerance): the faulted planet's vibration is
    amplitude-modulated at the rate it passes the sensor. The record's ring channel matches
    the series built from the record's own mesh-force channels (internal torque / base
    radius) to 1e-2 (rms over 15-100 Hz; measured 1.8e-3: window leakage across the slope
    of H and the truncation at |j| <= 60); without the weighting (a sensor that sees the mean
    of the planets) the error is 0.43, with the carrier turning the other way 0.68.
    The record spans 31 carrier turns, so the fault's lines (f_mesh / 31 = f_c 84/31) and
    every j f_c shift fall on the FFT grid.
    """
    modes = ((1500.0, 0.05, 400.0),)
    ring = Sensor("ring", "gearbox", "radial", modes=modes, noise_density=0.0,
                  paths=tuple((f"ring_planet{p}", 1.0) for p in (1, 2, 3)), planet_pass=True,
                  angle_deg=50.0)
    fs, f_c = 240.0, 0.3
    rec = simulate("srikanth2016", 31 / f_c, fs, 1, wind=STEADY, sensors=[ring],
                   mesh_waveform="constant", faults=["pitting:planet1:tooth=0"],
                   dt_s=1 / (fs * 40))
    n = rec.n_samples
    shift = 31                                                   # FFT bins per f_c
    meshes = {m["name"]: m for m in rec.metadata["simulator"]["meshes"]}
    win = np.hanning(n + 1)[:-1]
    force = [np.fft.fft(win * rec[f"stage1.ring_planet{p}/internal_torque"]
                        / meshes[f"stage1.ring_planet{p}"]["base_radius_m"]) for p in (1, 2, 3)]
    measured = np.fft.fft(win * rec["ring/acceleration/radial"])
    f = np.fft.fftfreq(n, 1 / fs)
    h = np.array([housing_response(abs(v), modes) for v in f])
    h = np.where(f < 0, np.conj(h), h)
    psi = planet_angles_rad(load_drivetrain("srikanth2016").stages[0])
    half, theta_s = 2 * np.pi / 3, math.radians(50.0)
    band = (np.abs(f) > 15) & (np.abs(f) < 100)

    def error(sense, weighted=True):
        pred = np.zeros(n, complex)
        for p in range(3):
            if not weighted:
                pred += force[p] / 3
                continue
            for j in range(-60, 61):
                c = planet_pass_coefficients([j], half)[0]
                pred += c * np.exp(1j * j * (psi[p] - theta_s)) * np.roll(force[p],
                                                                          sense * j * shift)
        return np.linalg.norm((measured - h * pred)[band]) / np.linalg.norm(measured[band])

    assert error(+1) < 1e-2
    assert error(+1, weighted=False) > 10 * error(+1)
    assert error(-1) > 10 * error(+1)
    # the faulted planet's force dominates: the ring sees it when planet 1 passes
    norms = [np.linalg.norm(F[band]) for F in force]
    assert norms[0] > 2 * max(norms[1:])
