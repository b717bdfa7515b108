"""Screening the drivetrain's own modes (cmtools.dynamics) end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cmtools.cli import main
from cmtools.drivetrain import load_drivetrain
from cmtools.errors import InputError
from cmtools.screening import as_mode_set, campbell
from cmtools.screening._coupling import coupling_target
from cmtools.screening._excitations import excitation_lines

import cmtools.dynamics as dyn  # noqa: E402


@pytest.fixture(scope="module")
def srikanth():
    dt = load_drivetrain("srikanth2016")
    modal = dyn.modes(dyn.torsional_lateral_model(dt))
    return dt, modal, campbell(dt, modal)


def test_modal_result_is_read_with_its_names(srikanth):
    _, modal, res = srikanth
    ms = as_mode_set(modal)
    elastic = np.flatnonzero(~modal.rigid)
    assert ms.frequencies_hz == pytest.approx(modal.frequency_hz[elastic])
    assert ms.orders == tuple(int(i) + 1 for i in elastic)
    assert list(ms.strain_energy_share.columns) == list(modal.springs)
    assert ms.kinetic_energy_share.to_numpy() == \
        pytest.approx(modal.kinetic_energy_share[elastic])
    assert res.modes.source == "modal"


def test_verdict_values_equal_the_modal_energy_shares(srikanth):
    """Every assessed value is the sum of the ModalResult's shares over the targets."""
    _, modal, res = srikanth
    assessed = [r for r in res.risks if r.verdict in ("risk", "low")]
    assert assessed and len(assessed) == len([r for r in res.risks if r.in_margin_range])
    for r in assessed:
        i = r.mode - 1
        table = (modal.strain_energy_share if r.metric == "strain_energy_share"
                 else modal.kinetic_energy_share)
        names = modal.springs if r.metric == "strain_energy_share" else modal.components
        expect = sum(table[i, names.index(t)] for t in r.targets)
        assert r.value == pytest.approx(expect, abs=1e-12)
        assert r.verdict == ("risk" if r.value >= r.threshold else "low")
        if r.kind == "mesh":                      # all the meshes of that stage, nothing else
            stage = r.excitation.split(".")[0]
            assert set(r.targets) == {s for s in modal.springs
                                      if s.startswith(stage + ".") and "bearing" not in s}


def test_shaft_lines_act_on_the_bodies_of_their_shaft():
    dt = load_drivetrain("srikanth2016")
    ex = {e.name: e for e in excitation_lines(dt)}
    comps = ("rotor", "carrier", "sun", "gear1", "gear2", "gear3", "generator", "planets")
    from cmtools.screening._coupling import match_names
    on = {k: set(match_names(comps, coupling_target(dt, ex[f"{k}.1x"])[1]))
          for k in ("shaft1", "shaft2", "shaft3")}
    assert on == {"shaft1": {"sun", "gear1"}, "shaft2": {"gear2"},
                  "shaft3": {"gear3", "generator"}}
    metric, pats = coupling_target(dt, ex["rotor.3p"])
    assert metric == "kinetic_energy_share" and match_names(comps, pats) == ["rotor"]


def test_default_uses_the_model_modes(tmp_path, capsys):
    assert main(["campbell", "-d", "srikanth2016", "-o", str(tmp_path)]) == 0
    risks = json.loads((tmp_path / "risks.json").read_text())
    assert risks and {r["verdict"] for r in risks} <= {"risk", "low", "clear"}
    # no physical parameters: the description's published set (seed 002 Table 7), unassessed
    assert main(["campbell", "-d", "zhang2017-2mw", "-o", str(tmp_path / "z")]) == 0
    risks = json.loads((tmp_path / "z" / "risks.json").read_text())
    assert {r["verdict"] for r in risks} <= {"unassessed", "clear"}
    # neither parameters nor a published set: a clear one-line error, exit status 2
    bare = tmp_path / "bare.toml"
    bare.write_text('[operating]\nspeed_rpm = { cut_in = 1000, rated = 1500, cut_out = 1800 }\n'
                    '[[stages]]\ntype = "parallel"\ngear = 97\npinion = 23\n')
    capsys.readouterr()
    assert main(["campbell", "-d", str(bare), "-o", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "natural_frequencies: must be given" in err


def test_unknown_model_name():
    from cmtools.screening._model import model_modes
    with pytest.raises(InputError, match="model: must be one of"):
        model_modes(load_drivetrain("srikanth2016"), model="fem")


def test_cli_model_option(tmp_path):
    assert main(["campbell", "-d", "srikanth2016", "--model", "torsional",
                 "-o", str(tmp_path)]) == 0
    crossings = json.loads((tmp_path / "crossings.json").read_text())
    dt = load_drivetrain("srikanth2016")
    modal = dyn.modes(dyn.torsional_model(dt))
    f = {round(x, 9) for x in modal.frequency_hz[~modal.rigid]}
    assert crossings and {round(c["natural_frequency_hz"], 9) for c in crossings} <= f
