"""Kinematic tables against the papers' tables (seed 002 Table 8, seed 004 Table 5, seed 003
Table 3) and the CWRU bearing geometry. The papers' own mistakes are asserted as mistakes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cmtools.drivetrain import load_drivetrain, parse_drivetrain
from cmtools.kinematics import frequency_table

# seed 002 Table 8 row name -> cmtools line name
TABLE8 = {
    "Rotor_1p": "rotor.1p", "Rotor_2p": "rotor.2p", "Rotor_3p": "rotor.3p", "Rotor_6p": "rotor.6p",
    "shaft 1_1p": "shaft1.1x", "shaft 1_2p": "shaft1.2x", "shaft 2_1p": "shaft2.1x",
    "shaft 2_2p": "shaft2.2x", "shaft 3_1p": "shaft3.1x", "shaft 3_2p": "shaft3.2x",
    "mesh1_1p": "stage1.mesh.1x", "mesh1_2p": "stage1.mesh.2x", "mesh1_3p": "stage1.mesh.3x",
    "mesh2_1p": "stage2.mesh.1x", "mesh2_2p": "stage2.mesh.2x", "mesh2_3p": "stage2.mesh.3x",
    "mesh3_1p": "stage3.mesh.1x", "mesh3_2p": "stage3.mesh.2x", "mesh3_3p": "stage3.mesh.3x",
}
# the three entries the reference README finds off by one unit in the last printed digit
LAST_DIGIT = {43.7322, 419.6943, 445.4853}


def _decimals(x: float) -> int:
    s = repr(float(x))
    return 0 if s.endswith(".0") else len(s.split(".")[1])


def _table(dt, speeds):
    t = frequency_table(dt, speeds)
    return {(r.name, r.speed_rpm): r.frequency_hz for r in t.itertuples()}


def test_seed002_table8_every_entry(reference):
    ref = reference("seed002_zhang2017")["table_8_excitation_frequencies"]
    speeds = ref["generator_speeds_rpm"]
    got = _table(load_drivetrain("zhang2017-2mw"), speeds)
    checked = 0
    for row in ref["rows"]:
        for speed, printed in zip(speeds, row["values"]):
            exact = got[(TABLE8[row["name"]], float(speed))]
            unit = 10.0 ** -_decimals(printed)
            tol = (2.0 if printed in LAST_DIGIT else 0.5) * unit + 1e-12
            assert abs(exact - printed) <= tol, (row["name"], speed, exact, printed)
            checked += 1
    assert checked == 57


def test_seed002_overall_ratio_is_not_115_2():
    dt = load_drivetrain("zhang2017-2mw")
    assert dt.ratio == pytest.approx(129883 / 1127, rel=1e-12)      # 115.2467, printed 115.2
    assert "profile-shifted" in " ".join(dt.notes)                   # 96 = 21 + 2*37 + 1


# seed 004 Table 5 row name -> cmtools line (the lss_mesh rows are checked separately)
TABLE5 = {"ms": "rotor", "lss": "shaft1", "ims": "shaft2", "hss": "shaft3"}


def _t5_name(name: str) -> str | None:
    base, harm = name.rsplit("_", 1)
    h = harm[0]
    if base == "ms":
        return f"rotor.{h}p"
    if base.endswith("_mesh"):
        stage = {"lss": 1, "ims": 2, "hss": 3}[base.split("_")[0]]
        return f"stage{stage}.mesh.{h}x"
    return f"{TABLE5[base]}.{h}x"


def _within_last_digit(exact: float, printed: float) -> bool:
    """Printed to 2 decimals or 4 significant figures, rounded or truncated: 1 unit."""
    unit = max(10.0 ** -_decimals(printed), 10.0 ** (math.floor(math.log10(abs(printed))) - 3))
    return abs(exact - printed) <= unit * (1 + 1e-9)


def test_seed004_table5_where_consistent(reference):
    ref = reference("seed004_zhu2015")["table_5_excitation_frequencies"]
    dt = load_drivetrain("zhang2017-2mw")
    got = _table(dt, [1050, 1790, 1900, 2000])
    n_ok = 0
    for row in ref["rows"]:
        if row["name"].startswith("lss_mesh"):
            continue
        name = _t5_name(row["name"])
        for speed, printed in zip([1050, 1790], row["values"][:2]):
            assert _within_last_digit(got[(name, float(speed))], printed), (row["name"], speed)
            n_ok += 1
    assert n_ok == 36


def test_seed004_cut_out_column_is_computed_at_2000_not_1900(reference):
    """Paper error: the column headed 1900 r/min matches 2000 r/min in every row."""
    ref = reference("seed004_zhu2015")["table_5_excitation_frequencies"]
    got = _table(load_drivetrain("zhang2017-2mw"), [1900, 2000])
    match_2000 = match_1900 = 0
    for row in ref["rows"]:
        name = _t5_name(row["name"])
        printed = row["values"][2]
        scale = 117 / 96 if row["name"].startswith("lss_mesh") else 1.0  # see next test
        match_2000 += _within_last_digit(got[(name, 2000.0)] * scale, printed)
        match_1900 += _within_last_digit(got[(name, 1900.0)] * scale, printed)
    assert match_2000 >= 20 and match_1900 <= 1, (match_2000, match_1900)
    assert got[("shaft3.1x", 2000.0)] == pytest.approx(33.33, abs=0.005)   # hss_1p printed 33.33
    assert got[("shaft3.1x", 1900.0)] == pytest.approx(31.667, abs=1e-3)   # not 33.33


def test_seed004_planetary_mesh_rows_use_z_sun_times_f_sun(reference):
    """Paper error: 004's lss_mesh = Z_sun x f_sun = 117 f_carrier; correct is Z_ring x f_carrier."""
    ref = reference("seed004_zhu2015")["table_5_excitation_frequencies"]
    printed = {r["name"]: r["values"] for r in ref["rows"]}["lss_mesh_1p"][0]   # 17.77 @1050
    got = _table(load_drivetrain("zhang2017-2mw"), [1050])
    ours = got[("stage1.mesh.1x", 1050.0)]
    sun = got[("shaft1.1x", 1050.0)]
    assert ours == pytest.approx(14.5774, abs=5e-5)           # = 96 x f_carrier (002 Table 8)
    assert 21 * sun == pytest.approx(printed, abs=0.005)       # what 004 printed
    assert abs(ours - printed) > 3.0                           # so the code must NOT match 004
    assert printed / ours == pytest.approx(117 / 96, rel=2e-3)


def test_seed003_printed_mesh_frequencies_from_preset(reference):
    ref = reference("seed003_srikanth2016")["table_3_characteristic_frequencies"]["rows"]
    printed = [r["value"] for r in ref if "mesh" in r["component"]]
    assert printed == [25.2, 83.8, 326.5]
    got = _table(load_drivetrain("srikanth2016"), [18])
    for k, p in enumerate(printed, start=1):
        assert got[(f"stage{k}.mesh.1x", 18.0)] == pytest.approx(p, abs=0.05)
    assert got[("rotor.3p", 18.0)] == pytest.approx(0.9, abs=1e-12)     # Table 3


def test_seed003_geometric_variant_and_ratio():
    geo = load_drivetrain("srikanth2016-geometric")
    got = _table(geo, [18])
    for k, f in enumerate([25.8, 85.42, 166.34], start=1):
        assert got[(f"stage{k}.mesh.1x", 18.0)] == pytest.approx(f, abs=0.005)
    assert geo.ratio == pytest.approx(34.654, abs=5e-4)                 # printed G
    assert load_drivetrain("srikanth2016").ratio == pytest.approx(34.01, abs=5e-3)
    assert geo.stages[0].equally_spaced and not load_drivetrain("srikanth2016").stages[0].equally_spaced


CWRU_RIG = {
    "name": "CWRU motor test rig", "reference": "rotor", "blades": 0,
    "bearings": [{"name": "drive end", "key": "de", "shaft": "rotor", "rolling_elements": 9,
                  "element_diameter_mm": 0.3126 * 25.4, "pitch_diameter_mm": 1.537 * 25.4}],
}


def test_cwru_6205_drive_end_bearing_frequencies():
    got = _table(parse_drivetrain(CWRU_RIG), [1797])
    expected = {"de.bpfo": 107.36, "de.bpfi": 162.18, "de.ftf": 11.93, "de.bsf.2x": 141.17}
    for name, f in expected.items():
        assert got[(name, 1797.0)] == pytest.approx(f, rel=5e-4), name
    assert got[("rotor.1x", 1797.0)] == pytest.approx(29.95, abs=1e-9)


def test_cwru_documented_multiples(shared_dir):
    import json

    meta = json.loads((shared_dir / "datasets/real/cwru_bearing/metadata.json").read_text())
    for key, brg in meta["bearings"].items():
        rig = {"name": "rig", "reference": "rotor", "blades": 0, "bearings": [{
            "name": key, "key": "b", "shaft": "rotor", "rolling_elements": brg["n_balls"],
            "element_diameter_mm": brg["ball_diameter_in"] * 25.4,
            "pitch_diameter_mm": brg["pitch_diameter_in"] * 25.4}]}
        got = _table(parse_drivetrain(rig), [60.0])        # 1 Hz shaft: lines = multiples
        doc = brg["documented_multiples_of_shaft"]
        assert got[("b.bpfi", 60.0)] == pytest.approx(doc["BPFI"], rel=5e-4)
        assert got[("b.bpfo", 60.0)] == pytest.approx(doc["BPFO"], rel=5e-4)
        assert got[("b.ftf", 60.0)] == pytest.approx(doc["FTF"], rel=5e-4)
        assert got[("b.bsf.2x", 60.0)] == pytest.approx(doc["rolling_element_2xBSF"], rel=5e-4)


def test_nrel5mw_ratio_stage_has_shaft_lines_but_no_mesh_lines():
    t = frequency_table(load_drivetrain("nrel5mw"), 1173.7)
    assert not (t.kind == "mesh").any()
    f = dict(zip(t.name, t.frequency_hz))
    assert f["rotor.1p"] == pytest.approx(1173.7 / 97 / 60, rel=1e-12)   # 12.1 rpm rotor
    assert f["shaft1.1x"] == pytest.approx(1173.7 / 60, rel=1e-12)


def test_table_over_many_speeds_scales_linearly():
    dt = load_drivetrain("zhang2017-2mw")
    speeds = np.linspace(1000, 2000, 11)
    t = frequency_table(dt, speeds)
    one = frequency_table(dt, 1.0).set_index("name")["frequency_hz"]
    for s, grp in t.groupby("speed_rpm"):
        np.testing.assert_allclose(grp.set_index("name")["frequency_hz"], one * s, rtol=1e-12)


def test_rig_presets_reproduce_the_documented_lines():
    cwru = _table(load_drivetrain("cwru-rig"), [1797])
    for name, f in {"de.bpfo": 107.36, "de.bpfi": 162.18, "de.ftf": 11.93, "de.bsf.2x": 141.17}.items():
        assert cwru[(name, 1797.0)] == pytest.approx(f, rel=5e-4), name
    assert cwru[("fe.bpfi", 1797.0)] == pytest.approx(4.9469 * 29.95, rel=5e-4)    # CWRU multiple
    mfpt = _table(load_drivetrain("mfpt-rig"), [1500])
    # the values MathWorks stored in the MFPT files at 25 Hz (their FTF is suspect: see README)
    for name, f in {"test.bpfo": 81.125, "test.bpfi": 118.875}.items():
        assert mfpt[(name, 1500.0)] == pytest.approx(f, rel=5e-4), name
    # stored BSF 63.91 Hz; the documented geometry gives 63.864 Hz (0.07 % apart)
    assert mfpt[("test.bsf", 1500.0)] == pytest.approx(63.91, rel=1e-3)
    assert mfpt[("test.ftf", 1500.0)] == pytest.approx(10.14, abs=0.005)   # not the stored 14.84


def test_identify_with_the_cwru_preset(shared_dir):
    from cmtools.analysis import identify
    from cmtools.records import from_mat

    rec = from_mat(shared_dir / "datasets/real/cwru_bearing/12k_Drive_End_IR007_0_105.mat",
                   fs_hz=12000)
    res = identify(rec, "cwru-rig", channel="de/acceleration", method="envelope")
    best = res.matched.sort_values("confidence", ascending=False)
    assert "de.bpfi" in set(best.match.head(5))
