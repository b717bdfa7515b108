"""identify on a field-like record: what a field system records of a 60 s, 2048 Hz
srikanth2016 simulation (translational accelerations, rotor speed, generator torque; no
ground truth, no metadata, no internal channels), with the right drivetrain and with one
whose every gear has one tooth more. benchmarks/validate_identify_field.py runs all ten
channels and a random-tone control."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from cmtools.analysis.identify import identify

# one worker builds the shared 60 s simulation (pytest -n: tests grouped by --dist loadgroup)
pytestmark = pytest.mark.xdist_group("srikanth_60s")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from validate_identify_field import explained_top, field_like, wrong_drivetrain  # noqa: E402

CHANNELS = ["planets/acceleration/tangential", "gear1/acceleration/y", "gear3/acceleration/y"]


@pytest.fixture(scope="module")
def field(srikanth_60s):
    rec = field_like(srikanth_60s)
    assert rec.ground_truth is None and not rec.metadata
    assert not any("internal" in n or "angular" in n for n in rec.names)
    return rec


@pytest.mark.parametrize("channel", CHANNELS)
def test_field_like_channel_is_explained_and_a_wrong_drivetrain_is_not(field, channel, tmp_path):
    """Right drivetrain: >= 85 % of the 30 strongest peaks explained (0.93 / 1.0 / 0.93 when
    written); wrong teeth: at most a third as many (0 when written) and drivetrain_mismatch;
    the speed comes from the rotor-speed channel and stays within its mean +- 3 sd."""
    right = identify(field, "srikanth2016", channel=channel)
    wrong = identify(field, wrong_drivetrain(tmp_path), channel=channel)
    r, w = explained_top(right), explained_top(wrong)
    print(channel, r, w, [x["code"] for x in wrong.warnings])
    assert r >= 0.85
    assert w <= r / 3
    assert any(x["code"] == "drivetrain_mismatch" for x in wrong.warnings)
    assert not any(x["code"] == "drivetrain_mismatch" for x in right.warnings)
    s = field.channel("rotor/speed").data
    for res in (right, wrong):
        assert res.details["speed_source"] == "mean of channel rotor/speed"
        assert abs(res.speed_rpm - s.mean()) <= 3 * s.std()
    # combination tones count only through a family whose collective chance is small
    fam = right.family_evidence.set_index("family")
    used = set(right.matched.loc[right.matched["kind"] == "combination", "family"])
    for f in used:
        assert fam.loc[f, "evident"] and fam.loc[f, "chance_probability"] <= 1e-3


def test_shipped_geometric_record_with_the_printed_teeth_warns_and_keeps_the_channel_speed(capsys):
    """srikanth2016-geometric-table1 (meshes 25.8 / 85.42 / 166.34 Hz) analysed with the
    printed-teeth preset (25.2 / 83.8 / 326.5 Hz): `identify --format json` warns
    drivetrain_mismatch, and the speed used stays within the rotor-speed channel's
    mean +- 3 sd (18.0024 rpm in 18.0006 +- 0.0104 when written), instead of being bent."""
    import json

    from cmtools.cli import main
    from cmtools.records import read_record

    rec = read_record("srikanth2016-geometric-table1")
    s = rec.channel("rotor/speed").data
    assert main(["identify", "srikanth2016-geometric-table1", "--drivetrain", "srikanth2016",
                 "--channel", "gear3/acceleration/y", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    codes = {w["code"] for w in out["warnings"]}
    assert "drivetrain_mismatch" in codes and all(set(w) == {"code", "message"} for w in out["warnings"])
    assert abs(out["speed_rpm"] - s.mean()) <= 3 * s.std()
    for p in out["peaks"]:
        assert {"match", "kind", "harmonic", "error_hz", "confidence", "explained"} <= set(p)
    # the right preset on the same record raises no mismatch
    right = identify(rec, "srikanth2016-geometric", channel="gear3/acceleration/y")
    assert not any(w["code"] == "drivetrain_mismatch" for w in right.warnings)
