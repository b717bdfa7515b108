"""CLI: presets, frequencies, demo; bad input exits 2 with one line and no traceback."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from cmtools.cli import main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cmtools", *args], capture_output=True,
                          text=True, timeout=120)


def test_frequencies_json_is_a_list_of_objects_with_the_table_columns(capsys):
    assert main(["frequencies", "--drivetrain", "zhang2017-2mw", "--speed", "1050,1790,1900",
                 "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"name", "kind", "source", "harmonic", "speed_rpm", "frequency_hz"} <= set(rows[0])
    mesh2 = {r["speed_rpm"]: r["frequency_hz"] for r in rows if r["name"] == "stage2.mesh.1x"}
    assert mesh2[1790.0] == pytest.approx(139.8981, abs=5e-5)     # seed 002 Table 8


def test_frequencies_csv_and_table(capsys):
    assert main(["frequencies", "-d", "srikanth2016", "--speed", "18", "--format", "csv",
                 "--kinds", "mesh"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("name,kind,source,harmonic,speed_rpm,frequency_hz")
    assert main(["frequencies", "-d", "srikanth2016"]) == 0     # default: the operating speeds
    out = capsys.readouterr().out
    assert "18 rpm [Hz]" in out and "stage3.mesh.1x" in out


def test_presets_lists_all(capsys):
    from cmtools.drivetrain import list_presets

    assert main(["presets", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["preset"] for r in rows] == list_presets()
    assert all(r["source"] for r in rows)


@pytest.mark.xdist_group("demo")          # one worker runs the demo (pytest -n, loadgroup)
def test_demo_prints_the_2mw_table_and_writes_the_report(demo_run):
    res, out = demo_run
    assert res.returncode == 0, res.stderr
    assert "1790 rpm" in res.stdout and "stage2.mesh.1x" in res.stdout
    assert "139.8981" in res.stdout                                  # seed 002 Table 8
    for name in ("srikanth2016.h5", "report/report.html", "report/report.md",
                 "report/report.json"):
        assert (out / name).is_file(), name
    report = json.loads((out / "report" / "report.json").read_text())
    from cmtools.report import validate_report_json

    validate_report_json(report)
    assert "report: " in res.stdout


@pytest.mark.parametrize("args, start", [
    (["frequencies", "-d", "nope"], "cmtools frequencies: error: drivetrain: unknown preset 'nope'"),
    (["frequencies", "-d", "zhang2017-2mw", "--speed", "-5"], "cmtools frequencies: error: --speed"),
    (["frequencies", "-d", "zhang2017-2mw", "--speed", "fast"], "cmtools frequencies: error: --speed"),
    (["frequencies", "-d", "missing.toml"], "cmtools frequencies: error: drivetrain: file"),
    (["frequencies"], "cmtools frequencies: error: the following arguments are required"),
    (["demo", "--duration", "0"], "cmtools demo: error: --duration: must be positive"),
])
def test_bad_input_exit_2_one_line(args, start):
    res = run_cli(*args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 or lines[0].startswith("usage:"), res.stderr
    assert lines[-1].startswith(start), res.stderr
    assert "Traceback" not in res.stderr


def test_bad_description_file_names_the_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[[stages]]\ntype = "parallel"\ngear = 97\npinion = 0\n')
    res = run_cli("frequencies", "-d", str(path), "--speed", "100")
    assert res.returncode == 2
    assert res.stderr.strip() == ("cmtools frequencies: error: stages[0].pinion: must be a "
                                  "positive integer up to 10000, got 0")


def test_help_everywhere():
    for args in (["--help"], ["frequencies", "--help"], ["presets", "--help"], ["demo", "--help"]):
        res = run_cli(*args)
        assert res.returncode == 0 and "usage:" in res.stdout
