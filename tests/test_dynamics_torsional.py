"""Torsional and torsional-lateral models from drivetrain descriptions; modal analysis.

References: closed forms (2- and 3-DOF chains), seed 001 Table 1 (NREL 5-MW two-inertia
model), ../shared/reference/README.md section D (8-DOF torsional model of seed 003, computed
independently there), symmetry (degenerate planet modes), energy conservation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cmtools.drivetrain import load_drivetrain, parse_drivetrain
from cmtools.dynamics import (
    Inertia, Spring, assemble, drivetrain_model, modes, torsional_lateral_model, torsional_model,
)
from cmtools.errors import InputError


# -- closed forms -------------------------------------------------------------------------

def test_two_dof_grounded_chain_matches_the_quadratic_closed_form():
    m1, m2, k1, k2 = 3.0, 1.5, 200.0, 80.0
    e = np.eye(2)
    model = assemble(["a", "b"], ["a", "b"], ["rotation"] * 2,
                     [Inertia("a", "rotation", m1, e[0]), Inertia("b", "rotation", m2, e[1])],
                     [Spring("ground", "shaft", k1, e[0]), Spring("ab", "shaft", k2, e[1] - e[0])])
    # det(K - w^2 M) = 0: m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0
    a, b, c = m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2
    w2 = sorted([(-b - math.sqrt(b * b - 4 * a * c)) / (2 * a), (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)])
    res = modes(model)
    assert res.omega_rad_s == pytest.approx(np.sqrt(w2), rel=1e-12)
    assert not res.rigid.any()
    # mass-normalised shapes
    assert res.shapes.T @ model.M @ res.shapes == pytest.approx(np.eye(2), abs=1e-12)


def test_three_dof_free_free_chain_has_0_k_3k_over_j():
    J, k = 2.0, 50.0
    e = np.eye(3)
    model = assemble([f"b{i}.rotation" for i in range(3)], ["b0", "b1", "b2"], ["rotation"] * 3,
                     [Inertia(f"b{i}", "rotation", J, e[i]) for i in range(3)],
                     [Spring("s01", "shaft", k, e[1] - e[0]), Spring("s12", "shaft", k, e[2] - e[1])])
    res = modes(model)
    assert res.rigid.tolist() == [True, False, False]
    assert np.isnan(res.damping_ratio[0])
    assert res.omega_rad_s[1:] ** 2 == pytest.approx([k / J, 3 * k / J], rel=1e-12)
    # middle body at rest in the first elastic mode (antisymmetric), ends share the energy
    assert res.kinetic_share(1, "b1") == pytest.approx(0.0, abs=1e-12)
    assert res.kinetic_share(1, "b0") == pytest.approx(0.5, abs=1e-12)
    assert res.labels[0].startswith("rigid-body")


# -- NREL 5-MW two-inertia model (seed 001 Table 1) ----------------------------------------

def test_nrel5mw_two_inertia_mode(reference):
    t1 = reference("seed001_gambier2017")["table_1_nrel5mw"]["items"]
    model = torsional_model(load_drivetrain("nrel5mw"))
    assert model.dofs == ("rotor.rotation", "generator.rotation")
    res = modes(model)
    jr, jg, nx = t1["Jr"]["value"], t1["Jg"]["value"], t1["nx"]["value"]
    ke, de = t1["Ke"]["value"], t1["De"]["value"]
    w = math.sqrt(ke * (1 / jr + 1 / (nx ** 2 * jg)))        # closed form, LSS-referred
    assert w == pytest.approx(13.965, abs=5e-4)
    assert res.omega_rad_s[1] == pytest.approx(w, rel=1e-10)
    assert res.frequency_hz[1] == pytest.approx(2.2227, abs=5e-5)
    assert 2 * math.pi * res.damped_frequency_hz[1] == pytest.approx(13.948, abs=5e-4)
    assert res.damping_ratio[1] == pytest.approx(0.050, abs=5e-4)
    assert res.damping_ratio[1] == pytest.approx(de / 2 * w * (1 / ke), rel=1e-6)
    assert res.kinetic_share(1, "generator") == pytest.approx(0.885, abs=5e-4)
    assert res.strain_share(1, "shaft.rotor") == pytest.approx(1.0)
    assert res.rigid[0] and res.frequency_hz[0] == 0.0
    assert "rotor vs generator torsion" in res.labels[1]
    assert "88.5 % of kinetic energy in the generator" in res.labels[1]


# -- seed 003 8-DOF torsional model (reference README section D) ----------------------------

def test_seed003_torsional_free_free_pitch_line_matches_reference():
    model = torsional_model(load_drivetrain("srikanth2016-geometric"), planets="lumped",
                            mesh_radius="pitch")
    assert model.dofs == tuple(f"{c}.rotation" for c in ("rotor", "carrier", "planets", "sun",
                                                         "gear1", "gear2", "gear3", "generator"))
    f = modes(model).frequency_hz
    ref = [0, 1.949, 58.87, 191.4, 278.9, 446.5, 685.3, 800.6]
    assert f[0] == 0.0
    assert f[1:] == pytest.approx(ref[1:], rel=1e-3)


def test_seed003_line_of_action_and_clamped_variants_match_reference():
    dt = load_drivetrain("srikanth2016-geometric")
    base = modes(torsional_model(dt, planets="lumped", mesh_radius="base")).frequency_hz
    assert base[1:] == pytest.approx([1.863, 55.71, 188.3, 263.6, 445.3, 664.1, 768.0], rel=1e-3)
    cl = modes(torsional_model(dt, planets="lumped", mesh_radius="pitch",
                               generator_clamped=True)).frequency_hz
    assert cl[0] == pytest.approx(0.316, abs=5e-4)
    assert cl[1] == pytest.approx(58.74, rel=1e-3)
    assert len(cl) == 7


def test_seed003_rigid_mode_is_the_kinematics():
    dt = load_drivetrain("srikanth2016-geometric")
    res = modes(torsional_model(dt, planets="lumped", mesh_radius="pitch"))
    phi = res.shapes[:, 0] / res.shapes[0, 0]
    # rotor : carrier : planet (absolute, reversed) : sun : gear1 : gear2 : gear3 : generator
    expect = [1, 1, -(86 - 32) / 32, 1 + 86 / 22, 1 + 86 / 22,
              -(1 + 86 / 22) * 58 / 19, (1 + 86 / 22) * 58 / 19 * 37 / 16,
              (1 + 86 / 22) * 58 / 19 * 37 / 16]
    assert phi == pytest.approx(expect, rel=1e-9)
    assert abs(phi[-1]) == pytest.approx(34.6543, abs=1e-4)


def test_seed003_paper_natural_frequencies_0p4_and_4p7_hz_are_not_reproducible():
    # Table 3 prints 0.4 and 4.7 Hz; no variant of the Table 2 model has them.
    dt = load_drivetrain("srikanth2016-geometric")
    for kw in ({"mesh_radius": "pitch"}, {"mesh_radius": "base"}):
        f = modes(torsional_model(dt, planets="lumped", **kw)).frequency_hz
        assert not np.any(np.abs(f - 0.4) < 0.05) and not np.any((f > 2.5) & (f < 50))
    f = modes(torsional_lateral_model(dt)).frequency_hz
    assert not np.any((f > 2.5) & (f < 50)), "no mode between 2.5 and 50 Hz, so none at 4.7 Hz"
    clamped = modes(torsional_model(dt, planets="lumped", mesh_radius="pitch",
                                    generator_clamped=True)).frequency_hz[0]
    assert abs(clamped - 0.4) / 0.4 > 0.2          # 0.316 Hz, 21 % below the printed 0.4


# -- planets: degenerate modes of a symmetric stage ------------------------------------------

def test_symmetric_planetary_stage_has_repeated_planet_modes():
    dt = load_drivetrain("srikanth2016-geometric")        # 3 equally spaced planets
    ind = modes(torsional_model(dt, planets="individual", mesh_radius="pitch"))
    lum = modes(torsional_model(dt, planets="lumped", mesh_radius="pitch"))
    f = ind.frequency_hz
    pairs = [i for i in range(1, len(f) - 1) if abs(f[i + 1] - f[i]) < 1e-9 * f[i]]
    assert len(pairs) == 1                                  # n - 1 = 2 planet modes, one pair
    i = pairs[0]
    for m in (i, i + 1):
        planet_ke = sum(ind.kinetic_share(m, f"planet{n}") for n in (1, 2, 3))
        assert planet_ke > 0.5
    # the in-phase model lacks exactly that pair; the rest is the same
    others = np.delete(f, [i, i + 1])
    assert others == pytest.approx(lum.frequency_hz, rel=1e-9)
    assert not np.any(np.abs(lum.frequency_hz - f[i]) < 1e-6 * f[i])


# -- torsional-lateral model (seed 003, 18 DOF) ------------------------------------------------

def test_seed003_torsional_lateral_has_18_dofs_and_exposes_mesh_vectors():
    model = torsional_lateral_model(load_drivetrain("srikanth2016"))
    assert model.n_dof == 18
    assert model.dof_kinds.count("rotation") == 8 and model.dof_kinds.count("translation") == 10
    V, k = model.mesh_vectors()
    assert V.shape == (18, 8)                     # 3 sun-planet, 3 ring-planet, 2 parallel meshes
    K0 = model.stiffness_without_meshes()
    assert model.K == pytest.approx(K0 + (V * k) @ V.T, rel=1e-12, abs=1e-3)
    m = model.spring("stage2.mesh")
    v = m.line_of_action
    a = math.radians(20)
    assert v[model.dof("gear1.rotation")] == pytest.approx(0.29 * math.cos(a))
    assert v[model.dof("gear2.rotation")] == pytest.approx(0.095 * math.cos(a))
    assert v[model.dof("gear1.y")] == pytest.approx(math.sin(a))
    assert v[model.dof("gear1.z")] == pytest.approx(math.cos(a))
    assert v[model.dof("gear2.z")] == pytest.approx(-math.cos(a))
    assert m.stiffness == 2.02e9 and m.contact_ratio == 1.6616
    # the planets' meshes differ only in the sun translation terms (in-phase lumping)
    p1, p2 = model.spring("stage1.sun_planet1").line_of_action, model.spring("stage1.sun_planet2").line_of_action
    rot = [model.dof(d) for d in model.dofs if d.endswith(".rotation")]
    assert p1[rot] == pytest.approx(p2[rot])
    assert not np.allclose(p1[[model.dof("sun.y"), model.dof("sun.z")]],
                           p2[[model.dof("sun.y"), model.dof("sun.z")]])


def test_stiff_bearings_recover_the_torsional_model():
    raw = _srikanth_dict()
    for st in raw["stages"]:
        st["bearing_stiffness_n_per_m"] = {k: v * 1e4 for k, v in st["bearing_stiffness_n_per_m"].items()}
    dt = parse_drivetrain(raw)
    lat = modes(torsional_lateral_model(dt)).frequency_hz
    tor = modes(torsional_model(dt, planets="lumped")).frequency_hz
    assert lat[:8] == pytest.approx(tor, rel=2e-4)


def test_energy_shares_sum_to_one_and_match_the_quadratic_forms():
    model = torsional_lateral_model(load_drivetrain("srikanth2016"))
    res = modes(model)
    assert res.kinetic_energy_share.sum(axis=1) == pytest.approx(np.ones(res.n_modes), abs=1e-12)
    el = res.elastic
    assert np.nansum(res.strain_energy_share[el], axis=1) == pytest.approx(np.ones(el.size), abs=1e-12)
    # strain energy = kinetic energy at the natural frequency (mass-normalised: w^2)
    phi = res.shapes[:, el]
    assert np.diag(phi.T @ model.K @ phi) == pytest.approx(res.omega_rad_s[el] ** 2, rel=1e-8)
    frame = res.to_frame()
    assert list(frame["mode"]) == list(range(1, 19))
    assert {"frequency_hz", "damping_ratio", "label", "top_component", "top_spring"} <= set(frame)
    assert res.damping_ratio[el] == pytest.approx(np.clip(res.damping_ratio[el], 0, 0.05 + 1e-9))


def _srikanth_dict() -> dict:
    import tomllib

    from cmtools.drivetrain import preset_path

    return tomllib.loads(preset_path("srikanth2016").read_text())


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("path, value, field", [
    (("rotor", "inertia_kg_m2"), -1.0, "rotor.inertia_kg_m2"),
    (("rotor", "inertia_kg_m2"), 0.0, "rotor.inertia_kg_m2"),
    (("shafts", "rotor", "stiffness_nm_per_rad"), 0.0, "shafts.rotor.stiffness_nm_per_rad"),
    (("generator", "inertia_kg_m2"), -93.0, "generator.inertia_kg_m2"),
])
def test_bad_physical_values_raise_one_line_errors_naming_the_field(path, value, field):
    raw = _srikanth_dict()
    d = raw
    for p in path[:-1]:
        d = d[p]
    d[path[-1]] = value
    with pytest.raises(InputError) as exc:
        torsional_model(parse_drivetrain(raw))
    msg = str(exc.value)
    assert msg.startswith(field) and "\n" not in msg


def test_assemble_rejects_zero_inertia_zero_stiffness_and_no_dofs():
    e = np.eye(1)
    with pytest.raises(InputError, match=r"^a\.inertia_kg_m2: must be positive, got 0"):
        assemble(["a"], ["a"], ["rotation"], [Inertia("a", "rotation", 0.0, e[0])], [])
    with pytest.raises(InputError, match=r"^s\.stiffness: must be positive, got -5"):
        assemble(["a"], ["a"], ["rotation"], [Inertia("a", "rotation", 1.0, e[0])],
                 [Spring("s", "shaft", -5.0, e[0])])
    with pytest.raises(InputError, match="at least one degree of freedom"):
        assemble([], [], [], [], [])


def kinematic_only(preset="zhang2017-2mw") -> dict:
    """A preset's description with every dynamic parameter removed (teeth, bearings kept)."""
    import tomllib
    from importlib import resources

    raw = tomllib.loads(resources.files("cmtools.drivetrain.presets").joinpath(
        f"{preset}.toml").read_text())
    for key in ("rotor", "shafts", "generator", "damping"):
        raw.pop(key, None)
    for st in raw["stages"]:
        for key in ("radius_m", "inertia_kg_m2", "mass_kg", "bearing_stiffness_n_per_m",
                    "mesh_stiffness_n_per_m", "contact_ratio"):
            st.pop(key, None)
    return raw


def test_drivetrain_without_parameters_lists_every_missing_field():
    with pytest.raises(InputError) as exc:
        torsional_model(parse_drivetrain(kinematic_only()))
    msg = str(exc.value)
    assert "\n" not in msg
    for f in ("rotor.inertia_kg_m2", "stages[0].inertia_kg_m2.carrier", "stages[0].mass_kg.planet",
              "stages[1].mesh_stiffness_n_per_m", "generator.inertia_kg_m2"):
        assert f in msg


def test_lateral_model_lists_missing_masses():
    raw = _srikanth_dict()
    del raw["stages"][1]["mass_kg"]
    with pytest.raises(InputError, match=r"stages\[1\]\.mass_kg\.gear"):
        torsional_lateral_model(parse_drivetrain(raw))


def test_bad_options_are_input_errors():
    dt = load_drivetrain("nrel5mw")
    with pytest.raises(InputError, match="^planets: must be individual or lumped"):
        drivetrain_model(dt, planets="some")
    with pytest.raises(InputError, match="needs rotor.hub_inertia_kg_m2, rotor.blade_inertia"):
        drivetrain_model(load_drivetrain("srikanth2016"), rotor="split")


def test_nrel5mw_split_rotor_matches_an_lss_referred_three_mass_chain():
    import scipy.linalg

    dt = load_drivetrain("nrel5mw")
    res = modes(torsional_model(dt, rotor="split"))
    r, nx = dt.rotor, 97.0
    J = np.diag([r.blade_inertia_kg_m2, r.hub_inertia_kg_m2, nx ** 2 * dt.generator.inertia_kg_m2])
    kb, ke = r.blade_stiffness_nm_per_rad, dt.shafts[0].stiffness_nm_per_rad
    K = np.array([[kb, -kb, 0], [-kb, kb + ke, -ke], [0, -ke, ke]])
    w = np.sqrt(np.clip(scipy.linalg.eigh(K, J, eigvals_only=True), 0, None))
    assert res.omega_rad_s[1:] == pytest.approx(w[1:], rel=1e-9)
    assert res.labels[1].startswith("blades vs generator torsion")


# -- damping -----------------------------------------------------------------------------------

def _nrel_dict() -> dict:
    import tomllib

    from cmtools.drivetrain import preset_path

    return tomllib.loads(preset_path("nrel5mw").read_text())


def test_overdamped_mode_reports_the_damping_ratio_of_its_two_real_poles():
    raw = _nrel_dict()
    raw["shafts"]["rotor"]["damping_nms_per_rad"] = 100 * 6.215e6     # 100 x De: zeta = 5.0
    res = modes(torsional_model(parse_drivetrain(raw)))
    assert res.damped_frequency_hz[1] == 0.0
    assert res.damping_ratio[1] == pytest.approx(5.0018, rel=1e-4)    # 100 x 0.050018


def test_explicit_zero_damping_is_kept_and_rayleigh_hits_its_anchors():
    raw = _nrel_dict()
    raw["shafts"]["rotor"]["damping_nms_per_rad"] = 0.0
    res = modes(torsional_model(parse_drivetrain(raw)))
    assert res.damping_ratio[1] == pytest.approx(0.0, abs=1e-12)
    dt = load_drivetrain("srikanth2016-geometric")        # no dampers: Rayleigh 5 %
    model = torsional_model(dt, planets="lumped", mesh_radius="pitch")
    assert model.damping_source.startswith("rayleigh 0.05")
    z = modes(model).damping_ratio
    assert z[1] == pytest.approx(0.05, rel=1e-6) and z[-1] == pytest.approx(0.05, rel=1e-6)
    assert np.all(z[2:-1] < 0.05)                           # between the anchors: less


def test_scaled_stiffness_and_planet_angles_for_the_simulator():
    model = torsional_lateral_model(load_drivetrain("srikanth2016"))
    assert [model.spring(f"stage1.ring_planet{n}").angle_deg for n in (1, 2, 3)] == \
        pytest.approx([0.0, 118.8679245, 241.1320755])
    f0 = modes(model).frequency_hz
    stiff = model.with_stiffness({"stage3.mesh": 4.0})
    assert stiff.spring("stage3.mesh").stiffness == pytest.approx(4.4e7)
    assert modes(stiff).frequency_hz[2] > f0[2] * 1.3     # the gear2-3 mesh mode stiffens
    with pytest.raises(InputError, match="^scale: unknown spring"):
        model.with_stiffness({"nope": 2.0})


# -- kinematics: the rigid-body mode is the gear train (independent: cmtools.kinematics) ------

@pytest.mark.parametrize("fixed, inp, out", [("ring", "carrier", "sun"), ("sun", "carrier", "ring"),
                                             ("carrier", "ring", "sun")])
@pytest.mark.parametrize("lateral", [False, True])
def test_rigid_mode_speed_ratios_match_the_kinematics(fixed, inp, out, lateral):
    from cmtools.kinematics import shaft_speeds

    raw = _srikanth_dict()
    st = raw["stages"][0]
    st.update(fixed=fixed, input=inp, output=out)
    st["inertia_kg_m2"] = {"carrier": 57.72, "planet": 1.12, "sun": 0.86, "ring": 20.0}
    st["inertia_kg_m2"][fixed] = 0.0
    st["mass_kg"]["ring"] = 300.0
    st["bearing_stiffness_n_per_m"]["ring"] = 3e9
    if fixed == "sun":
        del st["bearing_stiffness_n_per_m"]["sun"]
    dt = parse_drivetrain(raw)
    res = modes(drivetrain_model(dt, lateral=lateral))
    assert res.rigid.sum() == 1
    g = res.kinematic_factors
    sp = shaft_speeds(dt, 1.0, shaft="rotor").set_index("shaft")["speed_rpm"]
    dofs = res.dofs
    assert g[dofs.index("generator.rotation")] == pytest.approx(sp["shaft3"], rel=1e-9)
    assert g[dofs.index(f"{out}.rotation")] == pytest.approx(sp["shaft1"], rel=1e-9)
    assert g[dofs.index("gear2.rotation")] == pytest.approx(sp["shaft2"], rel=1e-9)
    assert f"{fixed}.rotation" not in dofs
