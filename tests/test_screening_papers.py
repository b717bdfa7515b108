"""Campbell crossings against seed 004 Table 6 and seed 002 Table 9 (papers' own mistakes named).

Crossing speeds are checked against an independent closed form of the 2 MW gearbox kinematics
(``../shared/reference/README.md`` section A), starting from the generator speed n (rpm):
f3 = n/60, f2 = f3*21/103, f1 = f2*23/97, f_carrier = f1*21/117, mesh1 = 96 f_carrier,
mesh2 = 97 f1, mesh3 = 21 f3; a line ``h * f_x`` meets ``f_n`` at ``n* = f_n / (h f_x per rpm)``.
"""

from __future__ import annotations

import pytest

from cmtools.drivetrain import load_drivetrain
from cmtools.screening import campbell

F3 = 1 / 60                      # Hz per generator rpm
F2 = F3 * 21 / 103
F1 = F2 * 23 / 97
FC = F1 * 21 / 117
SLOPE = {                         # closed-form slopes, Hz per generator rpm
    "rotor.1p": FC, "rotor.2p": 2 * FC, "rotor.3p": 3 * FC, "rotor.6p": 6 * FC,
    "shaft1.1x": F1, "shaft1.2x": 2 * F1, "shaft2.1x": F2, "shaft2.2x": 2 * F2,
    "shaft3.1x": F3, "shaft3.2x": 2 * F3,
    **{f"stage1.mesh.{h}x": h * 96 * FC for h in (1, 2, 3)},
    **{f"stage2.mesh.{h}x": h * 97 * F1 for h in (1, 2, 3)},
    **{f"stage3.mesh.{h}x": h * 21 * F3 for h in (1, 2, 3)},
}
CUT_IN, CUT_OUT = 1050.0, 1900.0


@pytest.fixture(scope="module")
def dt():
    return load_drivetrain("zhang2017-2mw")


def _by_alias(res) -> dict:
    """(mode, paper name) -> Crossing, for every alias of every line."""
    out = {}
    for c in res.crossings:
        for a in c.alias.split(","):
            out[(c.mode, a.strip())] = c
    return out


# --------------------------------------------------------------------------- seed 004
def test_seed004_table6_every_risk_frequency_crosses_its_excitation_in_range(dt, reference):
    ref = reference("seed004_zhu2015")
    t4 = ref["table_4_natural_frequencies"]
    rows = ref["table_6_risk_frequencies"]["rows"]
    # Table 6 quotes more digits than Table 4 (which truncates them): use Table 6's value
    # for the modes it lists, Table 4's for the others.
    freqs = dict(zip(t4["orders"], t4["frequencies"]))
    for r in rows:
        assert int(r["risk_frequency_Hz"] * 10) / 10 == pytest.approx(freqs[r["order"]])
        freqs[r["order"]] = r["risk_frequency_Hz"]
    res = campbell(dt, [freqs[o] for o in t4["orders"]])
    found = _by_alias(res)
    deviations = {}
    for r in rows:
        c = found[(r["order"], r["excitation"])]
        line = c.excitation
        exact = r["risk_frequency_Hz"] / SLOPE[line]
        assert c.crossing_speed_rpm == pytest.approx(exact, rel=1e-12)
        assert c.in_operating_range and CUT_IN < c.crossing_speed_rpm < CUT_OUT
        deviations[r["order"]] = (r["speed_rpm"] - exact) / exact
    # The printed speeds were read off the Campbell plot: -5.8 % to +5.5 % from the exact
    # crossings, e.g. order 3 (184.18 Hz x ims_mesh_2p) crosses at 1178.3 rpm, printed 1110.
    assert found[(3, "ims_mesh_2p")].crossing_speed_rpm == pytest.approx(1178.29, abs=0.01)
    assert min(deviations.values()) == pytest.approx(-0.058, abs=0.001)
    assert max(deviations.values()) == pytest.approx(+0.055, abs=0.001)
    assert all(abs(d) < 0.06 for d in deviations.values())


def test_seed004_wrong_planetary_mesh_formula_does_not_touch_table6(dt, reference):
    """004's lss_mesh rows use Z_sun*f_sun = 117 f_carrier; the correct line is 96 f_carrier."""
    ref = reference("seed004_zhu2015")
    t5 = {r["name"]: r["values"] for r in ref["table_5_excitation_frequencies"]["rows"]}
    ours = {e.name: e for e in campbell(dt, [1.72]).excitations}
    # ours is Z_ring * f_carrier (002's formula, Table 8 mesh1_1p 14.5774 Hz at 1050 rpm) ...
    assert ours["stage1.mesh.1x"].slope_hz_per_rpm == pytest.approx(96 * FC, rel=1e-12)
    assert ours["stage1.mesh.1x"].frequency_hz(1050) == pytest.approx(14.5774, abs=5e-5)
    # ... and 004 printed 117/96 = 1.219 times that (17.77 at 1050 rpm)
    assert t5["lss_mesh_1p"][0] == pytest.approx(117 * FC * 1050, abs=0.006)
    assert t5["lss_mesh_1p"][0] / ours["stage1.mesh.1x"].frequency_hz(1050) == \
        pytest.approx(117 / 96, abs=1e-3)
    # No Table 6 row names an lss_mesh line, and with EITHER formula no Table 4 natural
    # frequency crosses an lss_mesh harmonic inside 1050-1900 rpm: the error cannot change
    # the risk table, so the test keeps the correct formula and says so.
    assert not any(r["excitation"].startswith("lss_mesh")
                   for r in ref["table_6_risk_frequencies"]["rows"])
    for z in (96, 117):
        for h in (1, 2, 3):
            speeds = [f / (h * z * FC) for f in ref["table_4_natural_frequencies"]["frequencies"]]
            assert not any(CUT_IN < n < CUT_OUT for n in speeds), (z, h)
    res = campbell(dt, ref["table_4_natural_frequencies"]["frequencies"])
    assert not [c for c in res.crossings if c.source == "stage1" and c.in_operating_range]


def test_seed004_first_mode_meets_lss_2p_not_ims_2p(dt, reference):
    """004's text says 1.72 Hz meets ims_2p; that is impossible (ims_2p >= 7.14 Hz): lss_2p."""
    res = campbell(dt, [1.72])
    found = _by_alias(res)
    assert (1, "ims_2p") not in found
    c = found[(1, "lss_2p")]
    assert c.crossing_speed_rpm == pytest.approx(1.72 / SLOPE["shaft1.2x"], rel=1e-12)
    assert c.crossing_speed_rpm == pytest.approx(1067.4, abs=0.1)
    assert c.in_operating_range


# --------------------------------------------------------------------------- seed 002
TABLE8_SET = dict(kinds=("rotor", "shaft", "mesh"), shaft_harmonics=2, mesh_harmonics=3)


@pytest.fixture(scope="module")
def seed002(dt, reference):
    ref = reference("seed002_zhang2017")
    res = campbell(dt, ref["table_7_natural_frequencies"]["frequencies"], **TABLE8_SET)
    listed = {(o, row["excitation"]) for row in ref["table_9_risk_frequencies"]["rows"]
              for o in row["natural_frequency_orders"]}
    return ref, res, listed


def test_seed002_excitation_set_is_table8(seed002):
    ref, res, _ = seed002
    names = {r["name"] for r in ref["table_8_excitation_frequencies"]["rows"]}
    ours = {a.strip() for e in res.excitations for a in e.alias.split(",")} & names
    assert ours == names and len(res.excitations) == len(names) == 19
    for e in res.excitations:                      # slopes = the closed form
        assert e.slope_hz_per_rpm == pytest.approx(SLOPE[e.name], rel=1e-12)


def test_seed002_table9_listed_pairs(seed002):
    _, res, listed = seed002
    found = _by_alias(res)
    # the three listed pairs that do not intersect inside the strict 1050-1900 rpm range
    outside = {(1, "shaft 1_2p"): 1017.72, (9, "shaft 3_2p"): 1047.0, (14, "mesh2_1p"): 1914.14}
    for pair, speed in outside.items():
        c = found[pair]
        assert c.crossing_speed_rpm == pytest.approx(speed, abs=0.01)
        assert not c.in_operating_range
        assert c.in_margin_range                    # reported: inside the 5 % widened range
        assert c.nearest_approach_pct > 0           # with how close it gets
    # e.g. mesh2_1p reaches only 148.50 Hz at 1900 rpm against the 149.6 Hz mode
    assert found[(14, "mesh2_1p")].nearest_approach_hz == pytest.approx(149.6 - 148.4951,
                                                                         abs=1e-3)
    for pair in listed - set(outside):
        assert found[pair].in_operating_range, pair


def test_seed002_table9_missing_crossings(seed002):
    _, res, listed = seed002
    inside = {(c.mode, c.alias.split(",")[0].strip()) for c in res.crossings
              if c.in_operating_range}
    assert inside - listed == {(8, "shaft 3_1p"), (8, "mesh1_1p"), (11, "mesh1_3p"),
                               (12, "mesh1_3p"), (13, "mesh2_1p")}
    assert listed - inside == {(1, "shaft 1_2p"), (9, "shaft 3_2p"), (14, "mesh2_1p")}


def test_seed002_order12_mesh1_3p_hinges_on_rounding(seed002):
    """79.1 Hz x mesh1_3p crosses at 1899.2 rpm, 0.8 rpm inside cut-out; but 79.1 is rounded
    to 0.1 Hz, and anywhere in [79.05, 79.15) the crossing moves over [1897.97, 1900.37]
    rpm: the paper's data cannot decide whether it is in range. Reported, not tuned."""
    _, res, _ = seed002
    c = _by_alias(res)[(12, "mesh1_3p")]
    assert c.crossing_speed_rpm == pytest.approx(1899.17, abs=0.01)
    assert c.in_operating_range
    lo, hi = 79.05 / SLOPE["stage1.mesh.3x"], 79.15 / SLOPE["stage1.mesh.3x"]
    assert lo < CUT_OUT < hi
    assert (lo, hi) == (pytest.approx(1897.97, abs=0.01), pytest.approx(1900.37, abs=0.01))


def test_seed002_headline_rotor6p(seed002):
    _, res, _ = seed002
    c = _by_alias(res)[(1, "Rotor_6p")]
    assert c.crossing_speed_rpm == pytest.approx(1.64 / (6 * FC), rel=1e-12)
    assert c.crossing_speed_rpm == pytest.approx(1890.0, abs=0.1)
    assert c.in_operating_range
    # without shapes the paper's "no resonance" cannot be confirmed: unassessed, not safe
    risk = [r for r in res.risks if r.mode == 1 and r.excitation == "rotor.6p"][0]
    assert risk.verdict == "unassessed"
