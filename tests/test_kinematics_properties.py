"""Property tests over random gearboxes: ratios, mesh frequencies on both sides of every
mesh, and the Willis equation for every choice of fixed member."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given, settings, strategies as st

from cmtools.drivetrain import parse_drivetrain
from cmtools.kinematics import frequency_table, shaft_speeds
from cmtools.kinematics._planetary import member_speeds


@st.composite
def planetary(draw):
    sun = draw(st.integers(12, 60))
    planet = draw(st.integers(12, 60))
    shift = draw(st.integers(-2, 2))
    ring = sun + 2 * planet + shift
    planets = draw(st.integers(1, 6))
    assume((ring + sun) % planets == 0)
    fixed = draw(st.sampled_from(["ring", "sun", "carrier"]))
    return {"type": "planetary", "sun": sun, "planet": planet, "ring": ring,
            "planets": planets, "fixed": fixed}


parallel = st.builds(lambda g, p: {"type": "parallel", "gear": g, "pinion": p},
                     st.integers(10, 150), st.integers(10, 150))
stages = st.lists(st.one_of(planetary(), parallel), min_size=1, max_size=4)


def _mesh_sides(stage, f_in, f_out):
    """Return the mesh frequencies computed on each side of the stage's meshes (Hz)."""
    if stage["type"] == "parallel":
        return [stage["gear"] * abs(f_in), stage["pinion"] * abs(f_out)]
    zs, zr = stage["sun"], stage["ring"]
    io = {"ring": ("carrier", "sun"), "sun": ("carrier", "ring"), "carrier": ("ring", "sun")}
    inp, out = io[stage["fixed"]]
    w = {stage["fixed"]: 0.0, inp: f_in, out: f_out}
    return [zs * abs(w["sun"] - w["carrier"]), zr * abs(w["ring"] - w["carrier"])]


@settings(max_examples=60, deadline=None)
@given(stages, st.floats(1.0, 3000.0))
def test_speeds_multiply_and_meshes_agree_on_both_sides(stage_list, speed):
    dt = parse_drivetrain({"name": "random", "stages": stage_list, "reference": "rotor"})
    sp = shaft_speeds(dt, speed)["speed_rpm"].to_numpy() / 60.0       # signed Hz
    ratio = 1.0
    for st_ in dt.stages:
        ratio *= abs(st_.ratio)
    assert abs(sp[-1]) == pytest.approx(abs(sp[0]) * ratio, rel=1e-10)
    assert dt.ratio == pytest.approx(ratio, rel=1e-12)
    t = frequency_table(dt, speed, sidebands=0).set_index("name")["frequency_hz"]
    for k, stage in enumerate(stage_list, start=1):
        sides = _mesh_sides(stage, sp[k - 1], sp[k])
        for f in sides:
            assert t[f"stage{k}.mesh.1x"] == pytest.approx(f, rel=1e-10, abs=1e-12)
        if stage["type"] == "planetary":
            # the planet meshes the same number of teeth per second with sun and ring
            assert stage["planet"] * t[f"stage{k}.planet.spin_rel"] == pytest.approx(
                t[f"stage{k}.mesh.1x"], rel=1e-10, abs=1e-12)


@settings(max_examples=80, deadline=None)
@given(planetary(), st.floats(-500.0, 500.0).filter(lambda x: abs(x) > 1e-3))
def test_willis_equation_for_every_fixed_member(stage_dict, speed):
    dt = parse_drivetrain({"name": "p", "stages": [stage_dict], "reference": "rotor"})
    stage = dt.stages[0]
    for given_member in {"sun", "carrier", "ring"} - {stage.fixed}:
        w = member_speeds(stage, speed, given_member)
        assert w[stage.fixed] == 0.0
        # Willis: (w_s - w_c) = -(Z_r / Z_s) (w_r - w_c)
        lhs = w["sun"] - w["carrier"]
        rhs = -(stage.ring / stage.sun) * (w["ring"] - w["carrier"])
        assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-9 * abs(speed))
        assert w[given_member] == speed


def test_classic_ratios():
    ring_fixed = parse_drivetrain({"stages": [{"type": "planetary", "sun": 21, "planet": 37,
                                                 "ring": 96, "planets": 3}]})
    assert ring_fixed.stages[0].ratio == pytest.approx(1 + 96 / 21)
    star = parse_drivetrain({"stages": [{"type": "planetary", "sun": 20, "planet": 30,
                                           "ring": 80, "planets": 4, "fixed": "carrier"}]})
    assert star.stages[0].ratio == pytest.approx(-80 / 20)           # reverses
    sun_fixed = parse_drivetrain({"stages": [{"type": "planetary", "sun": 20, "planet": 30,
                                                "ring": 80, "planets": 4, "fixed": "sun"}]})
    assert sun_fixed.stages[0].ratio == pytest.approx(1 + 20 / 80)       # ring output: w_r = w_c (1 + Zs/Zr)
    assert math.isclose(parse_drivetrain({"stages": [{"type": "parallel", "gear": 97,
                                                       "pinion": 23}]}).ratio, 97 / 23)
