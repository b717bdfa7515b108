"""Harmonics are not modes: labels of `natural_frequencies` at a record's kinematic lines.

srikanth2016 at 18 rpm: stage-1 mesh 25.2 Hz (2x 50.4 Hz), stage-2 mesh 83.836 Hz; the
torsional-lateral model has modes at 1.853, 55.38 and 187.8 Hz (none within 1 % of 50.4 or
83.84 Hz). The synthetic record (tests/_oma_synth.py) holds a true broadband resonance put
exactly on the stage-2 mesh line (83.836 Hz, 1 %: a pole rejected at a kinematic line, since
no model mode is near), a resonance off every line (120 Hz, 1.5 %) and a pure tone at the
2x stage-1 mesh (50.4 Hz). Control: without a drivetrain the 83.84 Hz resonance is a mode.
"""

import pytest

from _oma_synth import mesh_line_record
from cmtools.oma import natural_frequencies

FS = 500.0


@pytest.fixture(scope="module")
def record():
    return mesh_line_record(FS)


def _row(res, f):
    rows = [r for r in res.rows if abs(r["frequency_hz"] - f) / f < 0.005]
    assert rows, [r["frequency_hz"] for r in res.rows]
    return rows[0]


def test_labels_with_the_drivetrain(record):
    # without the synchronous-average removal (which takes the 50.4 Hz tone out, see below)
    res = natural_frequencies(record, drivetrain="srikanth2016", band_hz=(30, 200),
                              max_order=40, remove_periodic=False, remove_lines=False)
    assert _row(res, 83.836364)["label"] == "harmonic"
    assert _row(res, 83.836364)["line"] == "stage2.mesh.1x"
    assert _row(res, 50.4)["label"] == "harmonic"
    assert _row(res, 120.0)["label"] == "mode"
    # no model mode near 120 Hz (nearest 55.4 and 187.8 Hz): unpaired
    assert _row(res, 120.0)["model_mode"] is None


def test_without_drivetrain_the_resonance_is_a_mode(record):
    res = natural_frequencies(record, band_hz=(30, 200), max_order=40, remove_lines=False)
    assert _row(res, 83.836364)["label"] == "mode"          # broad, Gaussian
    assert _row(res, 50.4)["label"] == "harmonic"           # narrow and sinusoidal


def test_periodic_removal_takes_the_tone_out(record):
    res = natural_frequencies(record, drivetrain="srikanth2016", band_hz=(30, 200),
                              max_order=40)
    # 50.4 Hz = 168 x the 0.3 Hz carrier revolution: its synchronous average is subtracted
    assert not [r for r in res.rows if abs(r["frequency_hz"] - 50.4) / 50.4 < 0.005
                and r["label"] == "mode"]
    assert any("removed" in n for n in res.notes)
    assert _row(res, 120.0)["label"] == "mode"
    assert _row(res, 83.836364)["label"] == "harmonic"
