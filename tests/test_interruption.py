"""Interruption, concurrency and path safety of simulate, report and batch.

Each run is a forked child (it inherits the imports, so a run costs its work, not Python's
start-up) that sends itself SIGINT, SIGTERM or SIGKILL at a chosen point: inside the
computation, during the final write (just before the rename that publishes a file) or while
an existing report is being replaced. Right after the kill a reader must find the previous
complete output, the new complete output, or a manifest that marks the set incomplete, never
an unmarked mix; the next run leaves no temporary files.

Figures are saved as a fixed small PNG here (``Figure.savefig`` patched for this module):
drawing them takes seconds per figure and is not what these tests are about.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from cmtools.batch._synthetic import synthetic_fleet
from cmtools.outputs import MANIFEST, verify_output_set

pytestmark = [pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork (POSIX)"),
              # module-scoped fixtures are built once: the module runs on one xdist worker
              pytest.mark.xdist_group("interruption")]
CTX = mp.get_context("fork") if hasattr(os, "fork") else None
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGKILL": signal.SIGKILL}
#: exit status of the CLI per signal (SIGKILL: the kernel's -9)
EXIT = {"SIGINT": 130, "SIGTERM": 143, "SIGKILL": -9}


@pytest.fixture(autouse=True, scope="module")
def cheap_figures():
    import io

    from matplotlib.figure import Figure

    real = Figure.savefig
    buf = io.BytesIO()
    real(Figure(figsize=(0.1, 0.1)), buf, format="png", dpi=10)
    png = buf.getvalue()

    def savefig(self, fname, *args, **kwargs):
        if hasattr(fname, "write"):
            fname.write(png)
        else:
            Path(fname).write_bytes(png)

    Figure.savefig = savefig
    yield
    Figure.savefig = real


def _temps(*folders) -> list[str]:
    return sorted(p.name for f in folders if Path(f).exists() for p in Path(f).rglob("*")
                  if ".cmtools-" in p.name)


def _child(target, *args):
    """Run ``target(*args)`` in a forked child; return its exit code (negative: signal)."""
    p = CTX.Process(target=target, args=args)
    p.start()
    p.join(300)
    if p.is_alive():                          # pragma: no cover - a hang is a failure
        p.kill()
        p.join()
        raise AssertionError("child did not stop")
    return p.exitcode


def _hooked(patch, sig, body):
    """Run ``body()`` with ``module.attr`` patched so that its ``nth`` call first sends
    ``sig`` to this process (os.replace: only renames of cmtools' temporaries count)."""
    import importlib

    module, attr, nth = patch
    mod = importlib.import_module(module)
    real = getattr(mod, attr)
    calls = [0]

    def hooked(*a, **k):
        if module != "os" or ".cmtools-" in str(a[0]):
            calls[0] += 1
            if calls[0] == nth:
                os.kill(os.getpid(), sig)
        return real(*a, **k)

    setattr(mod, attr, hooked)
    try:
        return body()
    finally:
        setattr(mod, attr, real)


def _run_cli_killed_at(argv, patch, sig):
    """Child body: the CLI with ``sig`` sent at ``patch``; exits with the CLI's status."""
    from cmtools.cli import main

    os._exit(_hooked(patch, sig, lambda: main(argv)))


# ----------------------------------------------------------------------------- simulate
@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("sim")


SIM_POINTS = {
    # inside the computation: the integrator's first call
    "computing": ("cmtools.simulation._simulate", "integrate", 1),
    # the final write: the HDF5 file is whole under its temporary name, not yet renamed
    "final-write": ("os", "replace", 1),
}


@pytest.mark.parametrize("point, sig", [("computing", "SIGINT"), ("computing", "SIGTERM"),
                                        ("final-write", "SIGTERM"), ("final-write", "SIGKILL")])
def test_simulate_interrupted(sim_dir, point, sig):
    out = sim_dir / f"{point}-{sig}.h5"
    previous = b"previous record"
    out.write_bytes(previous)
    argv = ["simulate", "-d", "srikanth2016", "--duration", "0.3", "--quiet", "-o", str(out)]
    code = _child(_run_cli_killed_at, argv, SIM_POINTS[point], SIGNALS[sig])
    assert code == EXIT[sig]
    assert out.read_bytes() == previous                       # the previous file, untouched
    left = _temps(sim_dir)
    assert bool(left) == (sig == "SIGKILL" and point == "final-write"), left
    if sig != "SIGKILL":
        return
    # the next run replaces the file and removes what the killed run left
    from cmtools.cli import main

    assert main(argv) == 0
    from cmtools.records import Record

    assert Record.load(out).n_samples == 300
    assert [t for t in _temps(sim_dir) if out.name in t] == []


# ----------------------------------------------------------------------------- report
@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fleet")
    paths = synthetic_fleet(folder, 4, corrupt=0, duration_s=2.0, fs_hz=1024.0,
                            internal_torque=False)
    return folder, paths


def _report_files(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")
            if p.is_file() and ".cmtools-" not in p.relative_to(folder).as_posix()}


REPORT_POINTS = {
    "rendering": ("cmtools.report._render", "render_markdown", 1),
    # while replacing: the manifest already says incomplete, the 2nd file is being moved in
    "replacing": ("os", "replace", 3),
    # the final write: every new file in place, the final manifest about to be written
    "final-manifest": ("cmtools.outputs", "atomic_write_text", 2),
}


@pytest.fixture(scope="module")
def reports(fleet):
    from cmtools.report import build_report

    _, paths = fleet
    return [build_report(p, "srikanth2016") for p in paths[:2]]


def _write_killed_at(report, out, patch, sig):
    """Child body: what ``cmtools report`` does after building the report (SIGTERM handled
    as the CLI does), with ``sig`` sent at ``patch``."""
    from cmtools.guard import Terminated, handle_sigterm
    from cmtools.report import write_report

    handle_sigterm()
    try:
        _hooked(patch, sig, lambda: write_report(report, out))
    except Terminated:
        os._exit(143)
    except KeyboardInterrupt:
        os._exit(130)
    os._exit(0)


@pytest.mark.parametrize("point, sig", [
    ("rendering", "SIGINT"), ("rendering", "SIGKILL"), ("replacing", "SIGTERM"),
    ("replacing", "SIGKILL"), ("replacing", "SIGINT"), ("final-manifest", "SIGTERM"),
    ("final-manifest", "SIGKILL")])
def test_report_interrupted_while_replacing(reports, tmp_path, point, sig):
    from cmtools.report import write_report

    out = tmp_path / "rep"
    write_report(reports[0], out)
    (out / "notes.txt").write_text("the user's own file")
    old = _report_files(out)
    code = _child(_write_killed_at, reports[1], out, REPORT_POINTS[point], SIGNALS[sig])
    assert code == EXIT[sig]
    ok, why = verify_output_set(out)
    now = _report_files(out)
    man = json.loads((out / MANIFEST).read_text())
    if ok:          # a whole set: the previous one (nothing was replaced yet)
        assert now == old
    else:           # marked: the manifest says the set is being replaced
        assert man["complete"] is False, why
    assert now["notes.txt"] == b"the user's own file"
    # the next run finishes the job and leaves nothing temporary
    write_report(reports[1], out)
    assert verify_output_set(out) == (True, [])
    assert json.loads((out / "report.json").read_text()) != json.loads(old["report.json"])
    assert (out / "notes.txt").read_text() == "the user's own file"
    assert _temps(out, tmp_path) == []


def test_report_cli_refuses_sigterm_cleanly(fleet, tmp_path):
    """The CLI end to end once: SIGTERM while replacing -> exit 143, set marked or whole."""
    _, paths = fleet
    from cmtools.cli import main

    out = tmp_path / "rep"
    assert main(["report", str(paths[0]), "-d", "srikanth2016", "-o", str(out)]) == 0
    argv = ["report", str(paths[1]), "-d", "srikanth2016", "-o", str(out)]
    code = _child(_run_cli_killed_at, argv, REPORT_POINTS["replacing"], signal.SIGTERM)
    assert code == 143
    assert json.loads((out / MANIFEST).read_text())["complete"] is False


# ----------------------------------------------------------------------------- batch
def _batch_child(argv, sig_after_first, sig):
    """Child: run a batch; a thread sends ``sig`` once the first report is complete."""
    import threading
    import time

    out = Path(argv[argv.index("-o") + 1])

    def watch():
        # a report's own folder, not its staging folder (".<name>.cmtools-...stage"), which
        # holds the manifest just before it is renamed into place
        while not [p for p in out.glob(f"*/{MANIFEST}") if not p.parent.name.startswith(".")]:
            time.sleep(0.02)
        os.kill(os.getpid(), sig)

    if sig_after_first:
        threading.Thread(target=watch, daemon=True).start()
    from cmtools.cli import main

    os._exit(main(argv))


@pytest.mark.parametrize("sig", SIGNALS)
def test_batch_interrupted_writes_the_summary_of_what_finished(fleet, tmp_path, sig):
    folder, paths = fleet
    out = tmp_path / "out"
    argv = ["batch", str(folder), "-d", "srikanth2016", "-o", str(out), "--workers", "2",
            "--no-figures"]
    code = _child(_batch_child, argv, True, SIGNALS[sig])
    assert code == EXIT[sig]
    if sig != "SIGKILL":
        doc = json.loads((out / "summary.json").read_text())
        assert doc["settings"]["interrupted"] is True
        ok = [r for r in doc["records"] if r["status"] == "ok"]
        stopped = [r for r in doc["records"] if r["status"] != "ok"]
        assert len(ok) >= 1 and len(stopped) >= 1, doc["records"]   # stopped before the end
        assert all(r["error"].startswith("interrupted") for r in stopped)
        for r in ok:                                                # each listed report whole
            assert verify_output_set(out / r["report_dir"]) == (True, [])
    for d in out.iterdir():        # whatever a report folder holds is whole or marked
        if d.is_dir() and (d / MANIFEST).exists():
            ok_set, _ = verify_output_set(d)
            assert ok_set or json.loads((d / MANIFEST).read_text())["complete"] is False
    # the next run completes the fleet, reuses the finished reports, leaves no temporaries
    from cmtools.cli import main

    assert main(argv) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["n_ok"] == doc["n_records"] == len(paths)
    assert "interrupted" not in doc["settings"]
    assert doc["n_skipped"] >= (1 if sig != "SIGKILL" else 0)
    assert _temps(out) == []


def test_two_batches_on_one_folder_end_with_a_consistent_summary(fleet, tmp_path):
    folder, paths = fleet
    out = tmp_path / "shared_out"
    argv = ["batch", str(folder), "-d", "srikanth2016", "-o", str(out), "--workers", "1",
            "--no-figures"]
    procs = [CTX.Process(target=_batch_child, args=(argv, False, 0)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(600)
    assert [p.exitcode for p in procs] == [0, 0]
    doc = json.loads((out / "summary.json").read_text())
    assert doc["n_ok"] == doc["n_records"] == len(paths)
    for r in doc["records"]:
        assert verify_output_set(out / r["report_dir"]) == (True, [])
    assert doc["n_skipped"] == len(paths)     # the second run found every report complete
    assert _temps(out) == []


# ----------------------------------------------------------------------------- paths
STEMS = ["..", "...", "<b>bold", "a&b", "记录 ü", "-rf", "CON", "x" * 200, "A", "a"]


def test_batch_paths_stay_inside_the_output_folder(fleet, tmp_path):
    _, paths = fleet
    src = tmp_path / "in"
    src.mkdir()
    inputs = []
    for stem, p in zip(STEMS, (paths * len(STEMS))[:len(STEMS)]):
        q = src / f"{stem}.h5"
        q.write_bytes(p.read_bytes())
        inputs.append(q)
    # things a bad name could hit: the output folder's parent and a sibling report
    out = tmp_path / "sub" / "out"
    out.parent.mkdir()
    guard = {out.parent / "report.html": b"not cmtools'", out.parent / "figures" / "x.png": b"x"}
    for p, data in guard.items():
        p.parent.mkdir(exist_ok=True)
        p.write_bytes(data)
    from cmtools.batch import run_batch

    # no figures: the folder names are under test (figure names inside a report folder:
    # test_channels_differing_by_punctuation_get_their_own_figures; a user's file in a
    # report's figures/ folder: tests/test_report_build.py)
    res = run_batch([str(q) for q in inputs], "srikanth2016", out, figures=False)
    assert res.n_errors == 0
    for p, data in guard.items():
        assert p.read_bytes() == data
    outside = {p for p in tmp_path.rglob("*")
               if not p.is_relative_to(out) and not p.is_relative_to(src)} - set(guard)
    assert outside == {out.parent, out.parent / "figures"}
    dirs = [r["report_dir"] for r in res.rows]
    assert len({d.casefold() for d in dirs}) == len(STEMS), dirs   # never shared
    for d in dirs:
        folder = (out / d).resolve()
        assert folder.parent == out.resolve() and not d.startswith(".")
        assert verify_output_set(folder) == (True, [])
    assert all(not any(part.startswith("..") for part in Path(d).parts) for d in dirs)


def test_channels_differing_by_punctuation_get_their_own_figures(tmp_path):
    from cmtools.records import Channel, Record
    from cmtools.report import build_report, write_report

    fs = 1024.0
    t = np.arange(2048) / fs
    # one slug for all three (gear3_acceleration_y), and case-insensitively for the second
    names = ["gear3/acceleration/y", "gear3/acceleration/Y", "_gear3/acceleration/y_"]
    chans = [Channel(n, np.sin(2 * np.pi * (50 + 10 * i) * t), "acceleration", "m/s^2")
             for i, n in enumerate(names)]
    rec = Record(chans, fs, metadata={"speed_rpm": 18.0})
    rep = build_report(rec, "srikanth2016", channels=names)
    out = write_report(rep, tmp_path / "r")
    figs = json.loads((out / "report.json").read_text())["figures"]
    spectra = [f for f in figs if f["id"].startswith("spectrum_")]
    assert len(spectra) == 3 and len({f["file"].casefold() for f in spectra}) == 3
    for f in spectra:
        assert (out / f["file"]).is_file()
