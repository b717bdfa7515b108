"""``cmtools modes`` and the modal figure."""

from __future__ import annotations

import json

import pytest

from cmtools.cli import main


def test_modes_json_lists_modes_with_frequency_damping_label_and_energy(capsys):
    assert main(["modes", "--drivetrain", "nrel5mw", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 2
    m = rows[1]
    assert {"frequency_hz", "damping_ratio", "label", "kinetic_energy_percent",
            "strain_energy_percent"} <= set(m)
    assert m["frequency_hz"] == pytest.approx(2.2227, abs=5e-5)
    assert m["damping_ratio"] == pytest.approx(0.05, abs=5e-4)
    assert m["kinetic_energy_percent"]["generator"] == pytest.approx(88.5, abs=0.05)
    assert rows[0]["rigid"] is True and rows[0]["damping_ratio"] is None


def test_modes_table_for_the_18_dof_model(capsys):
    assert main(["modes", "-d", "srikanth2016", "--model", "torsional-lateral"]) == 0
    out = capsys.readouterr().out
    assert "18 DOFs" in out and "rigid" in out and "rotor vs generator torsion" in out


def test_modes_bad_input_is_one_line_and_status_2(capsys, tmp_path):
    # zhang2017-2mw's teeth without its dynamic parameters (FORMAT.md's minimal example)
    bare = tmp_path / "kinematic.toml"
    bare.write_text('[operating]\nspeed_rpm = { cut_in = 1050, rated = 1790, cut_out = 1900 }\n'
                    '[[stages]]\ntype = "planetary"\nsun = 21\nplanet = 37\nring = 96\n'
                    '[[stages]]\ntype = "parallel"\ngear = 97\npinion = 23\n'
                    '[[stages]]\ntype = "parallel"\ngear = 103\npinion = 21\n')
    assert main(["modes", "-d", str(bare)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "needs rotor.inertia_kg_m2" in err
    assert main(["modes", "-d", "no-such-preset"]) == 2


def test_modal_plot_has_labelled_axes(tmp_path):
    from cmtools.drivetrain import load_drivetrain
    from cmtools.dynamics import modes, torsional_lateral_model

    res = modes(torsional_lateral_model(load_drivetrain("srikanth2016")))
    fig = res.plot(modes=[1, 2])
    axes = fig.axes
    assert len(axes) == 4
    assert all(a.get_xlabel() and (a.get_ylabel() or a.get_yticklabels()) for a in axes)
    assert "1.853 Hz" in axes[0].get_title(loc="left")
    fig.savefig(tmp_path / "modes.png")
    assert (tmp_path / "modes.png").stat().st_size > 10_000


def test_modes_state_space_models(capsys):
    assert main(["modes", "--model", "seed001:2M-R1", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    osc = [r for r in rows if r["label"] == "oscillatory pole pair"]
    assert len(osc) == 1 and osc[0]["pole_im"] == pytest.approx(13.893, abs=2e-3)
    assert main(["modes", "--model", "seed000", "--kh", "5e5", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert sum(r["rigid"] for r in rows) == 1                     # s9 = 0
    assert min(r["pole_im"] for r in rows if r["pole_im"] > 0) == pytest.approx(1.18, abs=0.02)
    assert main(["modes", "--model", "seed000", "--kh", "-1"]) == 2
    assert "--kh: must be positive" in capsys.readouterr().err
    assert main(["modes"]) == 2
    assert "--drivetrain: required" in capsys.readouterr().err
