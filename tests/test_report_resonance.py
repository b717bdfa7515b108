"""The report's resonance card screens the record's own drivetrain, as `cmtools campbell` does."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from cmtools.batch._synthetic import synthetic_record
from cmtools.drivetrain import load_drivetrain
from cmtools.report import build_report
from cmtools.screening import campbell
from cmtools.screening._model import model_modes

KEY = ["excitation", "mode", "verdict"]


@pytest.fixture(scope="module")
def record():
    return synthetic_record(18.0, duration_s=2.0, fs_hz=1024.0, seed=7)


@pytest.fixture(scope="module")
def cli_risks(tmp_path_factory):
    """risks.csv of `cmtools campbell -d srikanth2016` (the peer the card must agree with)."""
    from cmtools.cli import main

    out = tmp_path_factory.mktemp("campbell")
    assert main(["campbell", "-d", "srikanth2016", "-o", str(out)]) == 0
    return pd.read_csv(out / "risks.csv")


def _key(frame):
    f = frame[frame["in_margin_range"].astype(bool)]
    return sorted(zip(f["excitation"], f["mode"].astype(int), f["verdict"],
                      np.round(f["crossing_speed_rpm"].astype(float), 6)))


def test_default_card_is_the_records_drivetrain_with_the_campbell_commands_verdicts(
        record, cli_risks):
    rep = build_report(record, "srikanth2016")
    c = rep.campbell
    assert c.own_drivetrain and c.drivetrain == "srikanth2016"
    assert "model" in c.basis
    assert _key(c.risks) == _key(cli_risks)
    risk = c.risks[c.risks["verdict"] == "risk"]
    # the crossing the issue names: mode 3 (55.38 Hz) x stage1.mesh.2x at 19.78 rpm
    assert list(zip(risk["excitation"], risk["mode"])) == [("stage1.mesh.2x", 3)]
    assert risk["natural_frequency_hz"].iloc[0] == pytest.approx(55.38, abs=0.005)
    assert risk["crossing_speed_rpm"].iloc[0] == pytest.approx(19.78, abs=0.005)
    assert c.verdict.startswith("RISK: 1 crossing")


def test_campbell_drivetrain_without_a_list_is_screened_with_its_model(record, tmp_path,
                                                                       cli_risks):
    from cmtools.cli import main

    path = tmp_path / "rec.h5"
    record.save(path)
    assert main(["report", str(path), "-d", "srikanth2016", "--campbell-drivetrain",
                 "srikanth2016", "-o", str(tmp_path / "out")]) == 0
    data = json.loads((tmp_path / "out" / "report.json").read_text())
    assert data["campbell"] is not None and data["campbell"]["own_drivetrain"] is True
    assert _key(pd.DataFrame(data["campbell"]["risks"])) == _key(cli_risks)


def test_given_frequencies_take_the_shapes_of_the_model_modes_they_pair_with(record):
    dt = load_drivetrain("srikanth2016")
    modal = model_modes(dt)
    f = np.asarray(modal.frequency_hz)
    f = f[f > 1e-3] * 1.04                      # a measured set 4 % above the model
    rep = build_report(record, dt, natural_frequencies_hz=list(f))
    r = rep.campbell.risks
    inside = r[r["in_margin_range"].astype(bool)]
    assert len(inside) and not (inside["verdict"] == "unassessed").any()
    # the shares are the model's: the same value for the same (excitation, mode) pair
    ref = campbell(dt, modal, speed_range_rpm=(1.0, 40.0)).to_frame("risks")
    ref = ref.set_index(["excitation", "mode"])["value"]
    got = r.set_index(["excitation", "mode"])["value"]
    common = got.index.intersection(ref.index)
    assert len(common) >= len(inside)
    np.testing.assert_allclose(got[common].to_numpy(float), ref[common].to_numpy(float),
                               rtol=1e-12)


def test_frequencies_that_do_not_pair_stay_unassessed_and_say_why(record):
    zhang = load_drivetrain("zhang2017-2mw").natural_frequency_set()
    rep = build_report(record, "srikanth2016",
                       natural_frequencies_hz=list(zhang.frequencies_hz)[:6])
    r = rep.campbell.risks
    inside = r[r["in_margin_range"].astype(bool)]
    assert (inside["verdict"] == "unassessed").all()
    assert any("pair with a mode" in n for n in rep.campbell.notes)


def test_another_drivetrain_only_on_request_and_labelled(record):
    rep = build_report(record, "srikanth2016", campbell={"drivetrain": "zhang2017-2mw"})
    c = rep.campbell
    assert not c.own_drivetrain and c.drivetrain == "zhang2017-2mw"
    assert c.record_drivetrain == "srikanth2016" and "published" in c.basis


def test_nothing_to_screen_is_a_visible_note(record):
    # zhang2017-2mw's teeth without its dynamic parameters or published frequencies
    zhang = load_drivetrain("zhang2017-2mw")
    stages = tuple(dataclasses.replace(st, inertia_kg_m2={}, mass_kg={}, radius_m={},
                                       mesh_stiffness_n_per_m=({} if st.type == "planetary"
                                                               else None))
                   for st in zhang.stages)
    bare = dataclasses.replace(zhang, natural_frequencies=(), stages=stages,
                               rotor=dataclasses.replace(zhang.rotor, inertia_kg_m2=None))
    rep = build_report(record, "srikanth2016", campbell={"drivetrain": bare})
    assert rep.campbell is None
    assert any(n.startswith("resonance not screened") for n in rep.notes)
