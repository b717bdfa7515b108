"""Closed-form checks of the less common lines: planet bearings, hunting tooth, assembly
phases, sidebands, and the speed reference."""

from __future__ import annotations

import math

import pytest

from cmtools.drivetrain import parse_drivetrain
from cmtools.kinematics import frequency_table, shaft_speeds

GEARBOX = {
    "name": "test", "reference": "generator", "blades": 3,
    "stages": [{"type": "planetary", "sun": 20, "planet": 30, "ring": 80, "planets": 4},
               {"type": "parallel", "gear": 90, "pinion": 30}],
    "bearings": [{"name": "planet bearing", "key": "pb", "shaft": "stage1.planet",
                  "rolling_elements": 14, "element_diameter_mm": 20, "pitch_diameter_mm": 120}],
}


def table(speed=1500.0, **kw):
    dt = parse_drivetrain(GEARBOX)
    return dict(zip(frequency_table(dt, speed, **kw)["name"],
                    frequency_table(dt, speed, **kw)["frequency_hz"]))


def test_planetary_lines_closed_form():
    f = table()
    f_gen = 1500 / 60
    f_sun = f_gen / 3                     # 90/30
    f_c = f_sun / 5                       # 1 + 80/20
    assert f["rotor.1p"] == pytest.approx(f_c)
    assert f["stage1.mesh.1x"] == pytest.approx(80 * f_c)
    assert f["stage1.planet_pass"] == pytest.approx(4 * f_c)
    f_rel = 20 / 30 * (f_sun - f_c)
    assert f["stage1.planet.spin_rel"] == pytest.approx(f_rel)
    assert f["stage1.planet.spin"] == pytest.approx(abs(f_c - f_rel))
    assert f["stage1.sun.fault"] == pytest.approx(4 * (f_sun - f_c))
    # planet bearing: outer race turns with the planet relative to the carrier (pin)
    rho = 20 / 120
    assert f["pb.bpfo"] == pytest.approx(14 / 2 * f_rel * (1 - rho))
    assert f["pb.bpfi"] == pytest.approx(14 / 2 * f_rel * (1 + rho))
    assert f["pb.ftf"] == pytest.approx(f_rel / 2 * (1 + rho))
    assert f["pb.bsf"] == pytest.approx(120 / 40 * f_rel * (1 - rho ** 2))


def test_hunting_tooth_and_assembly_phases():
    f = table()
    mesh2 = f["stage2.mesh.1x"]
    # 90/30: gcd 30 -> 30 assembly phases; a tooth pair repeats every lcm = 90 mesh cycles
    assert f["stage2.mesh.hunting"] == pytest.approx(mesh2 * 30 / (90 * 30))
    assert f["stage2.mesh.assembly"] == pytest.approx(mesh2 / 30)
    mesh1 = f["stage1.mesh.1x"]
    assert f["stage1.sun_planet.hunting"] == pytest.approx(mesh1 * math.gcd(20, 30) / 600)
    assert f["stage1.ring_planet.hunting"] == pytest.approx(mesh1 * math.gcd(80, 30) / 2400)


def test_sidebands_name_their_carrier_and_modulation():
    dt = parse_drivetrain(GEARBOX)
    t = frequency_table(dt, 1500.0, sidebands=2)
    sb = t[t.kind == "sideband"].set_index("name")
    f = dict(zip(t.name, t.frequency_hz))
    row = sb.loc["stage2.mesh.1x-2*shaft1.1x"]
    assert row.carrier == "stage2.mesh.1x" and row.modulation == "shaft1.1x" and row.order == -2
    assert row.frequency_hz == pytest.approx(f["stage2.mesh.1x"] - 2 * f["shaft1.1x"])
    row = sb.loc["stage1.mesh.3x+1*stage1.planet_pass"]
    assert row.frequency_hz == pytest.approx(f["stage1.mesh.3x"] + f["stage1.planet_pass"])
    assert (t[t.kind == "sideband"].frequency_hz > 0).all()
    assert not (frequency_table(dt, 1500.0, sidebands=0).kind == "sideband").any()


def test_speed_given_on_another_shaft():
    dt = parse_drivetrain(GEARBOX)
    sp = shaft_speeds(dt, 10.0, shaft="rotor")
    assert sp.set_index("shaft").loc["shaft2", "speed_rpm"] == pytest.approx(-150.0)  # reversed
    a = frequency_table(dt, 10.0, shaft="rotor").set_index("name")["frequency_hz"]
    b = frequency_table(dt, 150.0).set_index("name")["frequency_hz"]
    assert a.to_numpy() == pytest.approx(b.to_numpy(), rel=1e-12)
