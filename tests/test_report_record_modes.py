"""report.json's natural frequencies from the record (operational modal analysis section).

The record is tests/test_oma_labels.py's: 4 channels, 240 s at 500 Hz, srikanth2016 at
18 rpm, a broadband resonance exactly on the stage-2 mesh line (83.836 Hz, 1 %: no model
mode within 1 % of that line, so it is a harmonic), one off every line (120 Hz, 1.5 %,
no model mode within 3 %: unpaired) and a tone at the stage-1 mesh 2x (50.4 Hz, removed
with the carrier's synchronous average). The section must list the 120 Hz mode within
0.5 % (test_oma_ssi's tolerance) with damping within 20 %, label the 83.84 Hz pole a
harmonic, validate against the schema and show on the resonance card; a record under
120 s gets the note instead. A mode paired with model mode 4 (187.81 Hz) identified at
190 Hz moves that mode's Campbell crossings to the identified frequency (crossing speed
``n* = f / slope`` exactly, the other modes' unchanged). Cost: about 4 s (one SSI run,
two Campbell screenings).
"""

import numpy as np
import pytest

from _oma_synth import mesh_line_record
from cmtools.drivetrain import load_drivetrain
from cmtools.records import Record
from cmtools.report._record_modes import card_lines, record_modes_section

jsonschema = pytest.importorskip("jsonschema")
FS = 500.0


@pytest.fixture(scope="module")
def record():
    return mesh_line_record(FS)


@pytest.fixture(scope="module")
def section(record):
    return record_modes_section(record, load_drivetrain("srikanth2016"), record.channels,
                                18.0)


def test_modes_from_the_record_are_listed_and_labelled(section):
    assert section["computed"] is True
    modes = [r for r in section["modes"] if r["label"] == "mode"]
    m = [r for r in modes if abs(r["frequency_hz"] - 120.0) / 120.0 < 0.005]
    assert len(m) == 1 and abs(m[0]["damping_ratio"] - 0.015) / 0.015 < 0.2
    assert m[0]["model_mode"] is None          # nearest model modes 55.4 and 187.8 Hz
    assert not [r for r in modes if abs(r["frequency_hz"] - 83.836) / 83.836 < 0.005]
    assert not [r for r in modes if abs(r["frequency_hz"] - 50.4) / 50.4 < 0.005]
    assert any("removed" in n for n in section["notes"])
    assert any("120" in line for line in card_lines(section))


def test_section_validates_against_the_schema(section):
    import json

    from cmtools._json import clean
    from cmtools.report import load_schema

    schema = load_schema()["properties"]["natural_frequencies_from_record"]
    jsonschema.validate(json.loads(json.dumps(clean(section))), schema,
                        cls=jsonschema.Draft202012Validator)


def test_short_record_gets_a_note_not_an_identification(record):
    short = Record.from_arrays({c.name: c.data[: int(60 * FS)] for c in record.channels}, FS,
                               metadata={"speed_rpm": 18.0})
    s = record_modes_section(short, load_drivetrain("srikanth2016"), short.channels, 18.0)
    assert s["computed"] is False and s["modes"] == []
    assert "60 s" in s["note"] and card_lines(s) == [s["note"]]
    off = record_modes_section(record, load_drivetrain("srikanth2016"), record.channels, 18.0,
                               enabled=False)
    assert off["computed"] is False and "oma=False" in off["note"]


def test_identified_frequencies_decide_the_verdict_for_their_modes():
    from cmtools.report._record_modes import measured_mode_set
    from cmtools.report._resonance import campbell_section

    dt = load_drivetrain("srikanth2016")
    row = {"frequency_hz": 190.0, "damping_ratio": 0.005, "frequency_std_hz": None,
           "damping_std": None, "mpc": 1.0, "mac_to_model": None, "model_mode": 4,
           "model_frequency_hz": 187.80752007, "label": "mode", "line": None}
    section = {"computed": True, "modes": [row]}
    ms, used = measured_mode_set(dt, section)
    assert used == 1
    notes = []
    model = campbell_section("auto", dt, None, 0.05, notes)
    measured = campbell_section("auto", dt, ms, 0.05, notes)
    a, b = model.crossings, measured.crossings
    on4 = b["mode"] == 4
    assert np.allclose(b.loc[on4, "natural_frequency_hz"], 190.0)
    ratio = (b.loc[on4, "crossing_speed_rpm"].to_numpy()
             / a.loc[a["mode"] == 4, "crossing_speed_rpm"].to_numpy())
    assert np.allclose(ratio, 190.0 / 187.80752007, rtol=1e-9)
    assert np.allclose(a.loc[a["mode"] != 4, "crossing_speed_rpm"],
                       b.loc[b["mode"] != 4, "crossing_speed_rpm"], rtol=1e-12)
    # nothing identified or paired: the model's own modes
    assert measured_mode_set(dt, {"computed": False, "modes": []}) == (None, 0)
