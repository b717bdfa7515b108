"""Bad drivetrain descriptions: one clear line naming the field, the value and what is allowed."""

from __future__ import annotations

import copy
import tomllib

import pytest

from cmtools.drivetrain import load_drivetrain, parse_drivetrain, list_presets
from cmtools.errors import InputError
from cmtools.kinematics import frequency_table

# the example of the foundation issue, verbatim
EXAMPLE = '''
name = "2 MW, 1 planetary + 2 parallel stages"
reference = "generator"          # the shaft that operating speeds refer to
blades = 3
[operating]
speed_rpm = { cut_in = 1050, rated = 1790, cut_out = 1900 }
[[stages]]
type = "planetary"
sun = 21
planet = 37
ring = 96
planets = 3
fixed = "ring"
[[stages]]
type = "parallel"
gear = 97
pinion = 23
[[stages]]
type = "parallel"
gear = 103
pinion = 21
[[bearings]]
name = "HSS drive end"
shaft = "generator"
rolling_elements = 9
element_diameter_mm = 7.94
pitch_diameter_mm = 39.04
contact_angle_deg = 0
'''


def base() -> dict:
    return tomllib.loads(EXAMPLE)


def test_issue_example_loads_as_written(tmp_path):
    path = tmp_path / "example.toml"
    path.write_text(EXAMPLE)
    dt = load_drivetrain(path)
    assert dt.name == "2 MW, 1 planetary + 2 parallel stages"
    assert dt.reference == "shaft3" and dt.operating.rated_rpm == 1790
    assert dt.bearings[0].key == "hss_de"
    assert any("profile-shifted" in n for n in dt.notes)     # 96 vs 21 + 2 x 37 = 95


def test_every_preset_loads_and_cites_its_source():
    for name in list_presets():
        dt = load_drivetrain(name)
        assert dt.source, name
        assert dt.assumed, name            # each preset says what is assumed


def _error(mutate) -> str:
    d = base()
    mutate(d)
    with pytest.raises(InputError) as exc:
        parse_drivetrain(d)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_missing_field():
    msg = _error(lambda d: d["stages"][1].pop("pinion"))
    assert msg.startswith("stages[1].pinion: required")


def test_wrong_type():
    msg = _error(lambda d: d["stages"][0].update(sun="21"))
    assert msg == "stages[0].sun: must be a positive integer up to 10000, got '21'"


@pytest.mark.parametrize("bad", [0, -3, 23.5])
def test_zero_negative_fractional_teeth(bad):
    msg = _error(lambda d: d["stages"][1].update(pinion=bad))
    assert msg == f"stages[1].pinion: must be a positive integer up to 10000, got {bad!r}"


def test_planets_that_cannot_be_assembled_equally_spaced():
    # 22/31/84 (seed 003's printed-GMF set): (84 + 22) / 3 = 35.33
    msg = _error(lambda d: d["stages"][0].update(sun=22, planet=31, ring=84))
    assert msg.startswith("stages[0]: planets cannot be equally spaced")
    assert "declare planet_angles_deg" in msg


def test_declared_planet_angles_are_checked():
    def bad_angles(d):
        d["stages"][0].update(sun=22, planet=31, ring=84, planet_angles_deg=[0, 120, 240])
    msg = _error(bad_angles)
    assert msg.startswith("stages[0].planet_angles_deg[1]: a planet cannot be assembled at 120 deg")
    d = base()
    d["stages"][0].update(sun=22, planet=31, ring=84, planet_angles_deg=[0, 118.8679, 241.1321])
    assert parse_drivetrain(d).stages[0].planet_angles_deg[1] == pytest.approx(118.8679)


def test_teeth_that_cannot_mesh():
    msg = _error(lambda d: d["stages"][0].update(ring=99))       # 99 - 95 = 4 > 2
    assert msg == ("stages[0].ring: teeth cannot mesh: ring must be within 2 teeth of "
                   "sun + 2 x planet = 95, got 99")


def test_bearing_on_unknown_shaft():
    msg = _error(lambda d: d["bearings"][0].update(shaft="shaft7"))
    assert msg.startswith("bearings[0].shaft: unknown shaft 'shaft7'; shafts are")
    assert "generator" in msg and "shaft3" in msg


def test_unknown_field_lists_the_allowed_ones():
    msg = _error(lambda d: d["stages"][1].update(pinon=23))
    assert msg.startswith("stages[1].pinon: unknown field; allowed:") and "pinion" in msg


@pytest.mark.parametrize("speed", [-5, float("nan"), "fast"])
def test_bad_speed(speed):
    with pytest.raises(InputError, match=r"^speed_rpm: must be a non-negative number, got"):
        frequency_table(parse_drivetrain(base()), speed)


def test_unknown_preset_lists_the_presets():
    with pytest.raises(InputError) as exc:
        load_drivetrain("zhang2018")
    msg = str(exc.value)
    assert msg.startswith("drivetrain: unknown preset 'zhang2018'; presets are ")
    for p in list_presets():
        assert p in msg


def test_toml_syntax_error_gives_the_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(EXAMPLE.replace("pinion = 23", "pinion = = 23"))
    with pytest.raises(InputError, match=r"^broken\.toml: TOML syntax error: .*line 17, column 10"):
        load_drivetrain(path)


def test_rig_without_stages_and_ratio_only_stage():
    rig = parse_drivetrain({"name": "rig", "bearings": [
        {"name": "test bearing", "shaft": "rotor", "rolling_elements": 8,
         "element_diameter_mm": 6.0, "pitch_diameter_mm": 30.0}]})
    assert rig.shaft_keys == ("rotor",) and rig.blades == 0
    assert rig.shaft("generator").key == "rotor"
    nrel = parse_drivetrain({"stages": [{"type": "ratio", "ratio": 97}]})
    assert nrel.ratio == 97


def test_shafts_may_be_renamed():
    d = base()
    d["shafts"] = {"shaft1": {"name": "lss"}, "generator": {"name": "hss"}}
    d["bearings"][0]["shaft"] = "hss"
    dt = parse_drivetrain(d)
    names = set(frequency_table(dt, 1790)["name"])
    assert {"lss.1x", "hss.1x", "shaft2.1x"} <= names
    bad = copy.deepcopy(d)
    bad["shafts"]["shaft2"] = {"name": "lss"}
    with pytest.raises(InputError, match=r"^shafts.shaft2.name: must be unique"):
        parse_drivetrain(bad)
