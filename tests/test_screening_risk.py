"""Risk verdicts: unassessed without shapes, thresholds that flip, margins, the modal protocol."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from cmtools.drivetrain import load_drivetrain
from cmtools.screening import MARGIN_PRESETS, as_mode_set, campbell

# generator rpm -> Hz slopes of the 2 MW gearbox (see test_screening_papers.py)
F1 = 1 / 60 * 21 / 103 * 23 / 97
FC = F1 * 21 / 117
MESH2 = 97 * F1


@pytest.fixture(scope="module")
def dt():
    return load_drivetrain("zhang2017-2mw")


def _modal(strain_mesh2=0.30, rotor_ke=0.05, blades_ke=0.10, percent=False):
    """Synthetic modal data with known shares: mode 1 = rigid, 2 = 1.64 Hz, 3 = 184.18 Hz."""
    scale = 100.0 if percent else 1.0
    ke = pd.DataFrame({"rotor": [0.3, rotor_ke, 0.01], "blades": [0.2, blades_ke, 0.01],
                       "sun": [0.1, 0.0, 0.30], "generator": [0.4, 1 - rotor_ke - blades_ke,
                                                              0.68]}) * scale
    se = pd.DataFrame({"shaft.rotor": [0.0, 0.9, 0.1], "stage2.mesh": [0.0, 0.0,
                                                                       strain_mesh2],
                       "stage3.mesh": [0.0, 0.1, 0.9 - strain_mesh2]}) * scale
    return {"frequencies_hz": [0.0, 1.64, 184.18], "kinetic_energy_share": ke,
            "strain_energy_share": se, "labels": ["rigid", "rotor vs generator", "ims mesh"]}


def _risk(res, mode, line):
    return [r for r in res.risks if r.mode == mode and r.excitation == line][0]


def test_frequency_list_gives_unassessed_not_safe(dt):
    res = campbell(dt, [1.64, 184.18])
    assert res.risks and {r.verdict for r in res.risks} == {"unassessed"}
    for r in res.risks:
        assert math.isnan(r.value) and "without mode shapes" in r.reason
        assert "not safe" in r.reason


def test_mesh_verdict_flips_at_strain_threshold(dt):
    modal = _modal(strain_mesh2=0.30)
    r = _risk(campbell(dt, modal, strain_threshold=0.30), 3, "stage2.mesh.2x")
    assert (r.verdict, r.metric, r.targets) == ("risk", "strain_energy_share", ("stage2.mesh",))
    assert r.value == pytest.approx(0.30) and r.threshold == 0.30
    assert r.crossing_speed_rpm == pytest.approx(184.18 / (2 * MESH2), rel=1e-12)
    assert "30.0 % of the mode's strain energy is in stage2.mesh >= threshold 30.0 %" in r.reason
    r = _risk(campbell(dt, modal, strain_threshold=0.3001), 3, "stage2.mesh.2x")
    assert r.verdict == "low" and "< threshold 30.0 %" in r.reason


def test_rotor_verdict_flips_at_kinetic_threshold(dt):
    modal = _modal(rotor_ke=0.05, blades_ke=0.10)           # rotor + blades = 15 %
    r = _risk(campbell(dt, modal, kinetic_threshold=0.15), 2, "rotor.6p")
    assert r.verdict == "risk" and set(r.targets) == {"rotor", "blades"}
    assert r.value == pytest.approx(0.15)
    assert r.crossing_speed_rpm == pytest.approx(1.64 / (6 * FC), rel=1e-12)
    assert _risk(campbell(dt, modal, kinetic_threshold=0.16), 2, "rotor.6p").verdict == "low"


def test_shares_in_percent_are_accepted_and_rigid_modes_skipped(dt):
    a = campbell(dt, _modal(percent=False))
    b = campbell(dt, _modal(percent=True))
    assert [r.value for r in a.risks] == pytest.approx([r.value for r in b.risks], nan_ok=True)
    assert any("rigid-body" in n for n in a.notes)
    assert a.modes.orders == (2, 3)


def test_margin_widens_the_screened_range(dt):
    """149.6 Hz x mesh2_1p crosses at 1914.1 rpm: outside 1050-1900, inside +5 %."""
    modal = {"frequencies_hz": [149.6], "strain_energy_share": {"stage2.mesh": [0.5]},
             "kinetic_energy_share": {"generator": [1.0]}}
    strict = campbell(dt, modal, speed_range_rpm=(1000, 2000), margin=0.0)
    r = _risk(strict, 1, "stage2.mesh.1x")
    assert r.verdict == "clear" and not r.in_margin_range
    assert r.crossing_speed_rpm == pytest.approx(149.6 / MESH2, rel=1e-12)
    for m in (0.05, "gl2010", "api684"):
        res = campbell(dt, modal, margin=m)
        assert _risk(res, 1, "stage2.mesh.1x").verdict == "risk"
    res = campbell(dt, modal, margin="api684")
    assert res.margin == MARGIN_PRESETS["api684"].fraction == 0.10
    assert res.margin_range_rpm == pytest.approx((0.9 * 1050, 1.1 * 1900))
    assert "API" in res.margin_source


def test_no_matching_element_is_unassessed(dt):
    modal = {"frequencies_hz": [184.18], "strain_energy_share": {"spring_a": [1.0]},
             "kinetic_energy_share": {"body_a": [1.0]}}
    r = _risk(campbell(dt, modal), 1, "stage2.mesh.2x")
    assert r.verdict == "unassessed" and "stage2.mesh" in r.reason


def test_acts_on_override(dt):
    modal = {"frequencies_hz": [184.18], "strain_energy_share": {"spring_a": [0.4]},
             "kinetic_energy_share": {"body_a": [1.0]}}
    r = _risk(campbell(dt, modal, acts_on={"stage2": ["spring_a"]}), 1, "stage2.mesh.2x")
    assert r.verdict == "risk" and r.value == pytest.approx(0.4)


def test_planetary_mesh_sums_every_planet_mesh(dt):
    """Planetary meshes are split per planet; the stage's share is their sum."""
    se = {"stage1.sun_planet1": [0.1], "stage1.sun_planet2": [0.1], "stage1.ring_planet1": [0.05],
          "stage2.mesh": [0.75]}
    f = 2 * 96 * FC * 1500                                 # stage1.mesh.2x at 1500 rpm
    r = _risk(campbell(dt, {"frequencies_hz": [f], "strain_energy_share": se}), 1,
              "stage1.mesh.2x")
    assert r.value == pytest.approx(0.25) and len(r.targets) == 3
    assert r.crossing_speed_rpm == pytest.approx(1500.0, rel=1e-12)


def test_crossing_margins_and_nearest_approach(dt):
    res = campbell(dt, [1.64])
    c = [c for c in res.crossings if c.excitation == "shaft1.2x"][0]    # at 1017.7 rpm
    slope = 2 * F1
    assert c.separation_at_rated_pct == pytest.approx(100 * (slope * 1790 - 1.64) / 1.64)
    assert c.nearest_approach_speed_rpm == 1050.0
    assert c.nearest_approach_hz == pytest.approx(slope * 1050 - 1.64, rel=1e-12)
    assert c.separation_from_range_pct == pytest.approx(100 * (1050 - 1.64 / slope) / 1050)
    assert c.separation_from_range_pct == pytest.approx(3.074, abs=1e-3)   # < 5 %: in margin
    inside = [c for c in res.crossings if c.excitation == "rotor.6p"][0]
    assert inside.separation_from_range_pct == 0.0
    assert inside.nearest_approach_hz == 0 and inside.in_operating_range


def test_modeset_protocol_from_object():
    class Modal:                                   # attribute protocol, as a dynamics result
        frequencies_hz = np.array([0.0, 2.0])
        kinetic_energy_share = pd.DataFrame({"rotor": [1.0, 0.2], "generator": [0.0, 0.8]})
        strain_energy_share = None
    ms = as_mode_set(Modal())
    assert ms.has_shapes and list(ms.frequencies_hz) == [2.0] and ms.orders == (2,)
    assert ms.kinetic_energy_share.iloc[0]["generator"] == pytest.approx(0.8)
