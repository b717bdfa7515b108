"""Figures agree with the text: legend counts are the headline counts, every label sits on a
marker, natural-frequency markers carry their frequency."""

from __future__ import annotations

import re

import numpy as np
import pytest
from matplotlib.text import Annotation

from cmtools.batch._synthetic import synthetic_record
from cmtools.drivetrain import load_drivetrain
from cmtools.kinematics import frequency_table
from cmtools.records import Channel, Record
from cmtools.report import build_report
from cmtools.report._figures import _LABELS, spectrum_figure

SPEED = 18.0


def _free(table, lo, hi, clearance_hz):
    f = np.sort(table["frequency_hz"].to_numpy())
    for cand in np.arange(lo, hi, 0.37):
        if np.min(np.abs(f - cand)) > clearance_hz:
            return float(cand)
    raise AssertionError("no free frequency")


@pytest.fixture(scope="module")
def report():
    """A synthetic record (known tones) plus one foreign tone (unexplained) and one tone
    near a given natural frequency (a candidate), so every category is present."""
    rec = synthetic_record(SPEED, duration_s=4.0, fs_hz=2048.0, noise=0.02, seed=3)
    table = frequency_table(load_drivetrain("srikanth2016"), SPEED)
    f_bad = _free(table, 130.0, 160.0, 2.0)
    f_nat = _free(table, 400.0, 450.0, 2.0)
    t = rec.time_s()
    x = rec["gearbox/acceleration/y"] + 0.3 * np.sin(2 * np.pi * f_bad * t) \
        + 0.3 * np.sin(2 * np.pi * f_nat * t)
    chans = [Channel("gearbox/acceleration/y", x, "acceleration", "m/s^2")] + \
        [c for c in rec.channels if c.name != "gearbox/acceleration/y"]
    rec2 = Record(chans, rec.fs_hz, metadata=dict(rec.metadata), ground_truth=rec.ground_truth)
    return build_report(rec2, "srikanth2016", natural_frequencies_hz=[f_nat * 1.01])


def _legend_counts(ax) -> dict:
    out = {}
    for text in ax.get_legend().get_texts():
        for cat, label in _LABELS.items():
            m = re.fullmatch(re.escape(label) + r" \((\d+)(, \d+ strongest marked)?\)",
                             text.get_text())
            if m:
                out[cat] = int(m.group(1))
    return out


def _figures(report):
    thr = report.confidence_threshold
    c = report.campbell
    natural = list(zip(c.natural_frequencies_hz, c.result.modes.orders))
    return [(cs, spectrum_figure(cs, report.kinematics, thr, natural)) for cs in report.spectra]


def test_legend_counts_are_the_headline_counts(report):
    s = report.summary()
    assert s["n_unexplained"] >= 1 and s["n_natural_candidates"] >= 1 and s["n_matched"] >= 5
    total = {"matched": 0, "natural_candidate": 0, "unexplained": 0}
    ov = report.overview.set_index("channel")
    for cs, fig in _figures(report):
        got = _legend_counts(fig.axes[0])            # the full-band panel
        for cat in total:
            total[cat] += got.get(cat, 0)
        if cs.channel in ov.index:                   # the first-screen row of that channel
            row = ov.loc[cs.channel]
            assert (got.get("matched", 0), got.get("natural_candidate", 0),
                    got.get("unexplained", 0)) == (row.n_matched, row.n_natural_candidates,
                                                   row.n_unexplained)
    assert total == {"matched": s["n_matched"], "natural_candidate": s["n_natural_candidates"],
                     "unexplained": s["n_unexplained"]}


def test_every_label_sits_on_a_marker_and_natural_markers_carry_their_frequency(report):
    c = report.campbell
    for cs, fig in _figures(report):
        for ax in fig.axes:
            if not ax.axison:
                continue
            markers = set()
            for line in ax.get_lines():
                if line.get_linestyle() in ("None", "", " ") and line.get_marker() not in \
                        (None, "None", ""):
                    markers.update(zip(np.round(line.get_xdata(), 9),
                                       np.round(line.get_ydata(), 9)))
            labels = [a for a in ax.texts if isinstance(a, Annotation)]
            for a in labels:
                x, y = a.xy
                assert (round(x, 9), round(y, 9)) in markers, a.get_text()
            lo, hi = ax.get_xlim()
            texts = " ".join(t.get_text() for t in ax.texts)
            for f in c.natural_frequencies_hz:
                if lo <= f <= hi:
                    assert f"{f:.4g}" in texts, (cs.channel, f)


_PARALLEL_CHECK = r"""
import hashlib, json, sys, tempfile, threading
from pathlib import Path
from cmtools.batch._synthetic import synthetic_record
from cmtools.report import build_report
from cmtools._workers import worker_count
from cmtools.report._figures import render_figures

import numpy as np
rec = synthetic_record(18.0, duration_s=2.0, fs_hz=1024.0, noise=0.02, seed=5)
rep = build_report(rec, "srikanth2016", campbell=None, jobs=1)
par = build_report(rec, "srikanth2016", campbell=None, jobs=2)
out = {"threads": threading.active_count(), "jobs": worker_count(2),
       "channels": len(rep.spectra),
       "same_peaks": bool(rep.identified.equals(par.identified)),
       "same_spectra": all(np.array_equal(a.spectrum.values, b.spectrum.values)
                           for a, b in zip(rep.spectra, par.spectra)),
       "same_warnings": rep.warnings == par.warnings}
lines = []
for jobs in (1, 2):
    d = Path(tempfile.mkdtemp())
    figs = render_figures(rep, d, progress=lines.append, jobs=jobs)
    out[str(jobs)] = {f["id"]: hashlib.sha256((d / (f["id"] + ".png")).read_bytes()).hexdigest()
                      for f in figs}
    out[f"order{jobs}"] = [f["id"] for f in figs]
out["lines"] = lines
print(json.dumps(out))
"""


def test_two_processes_give_the_same_report_and_the_same_figure_bytes():
    """Forked workers (in a process with no other thread) analyse the channels into the
    same peaks, spectra and warnings, and draw the same PNG bytes, in the same figure list
    order, with a progress line per channel figure."""
    import json
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-c", _PARALLEL_CHECK], capture_output=True,
                         text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-2000:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["threads"] == 1 and out["jobs"] == 2 and out["channels"] == 2
    assert out["same_peaks"] and out["same_spectra"] and out["same_warnings"]
    assert out["1"] == out["2"] and len(out["1"]) >= 3          # a pool needs >= 3
    assert out["order1"] == out["order2"]
    n_spectra = sum(i.startswith("spectrum_") for i in out["order1"])
    assert len(out["lines"]) == 2 * n_spectra


def test_figure_jobs_fall_back_to_one_process_beside_other_threads():
    import threading

    from cmtools._workers import worker_count as figure_jobs
    from cmtools.errors import InputError

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert figure_jobs(4) == 1 and figure_jobs("auto") == 1   # never fork beside a thread
    finally:
        stop.set()
        t.join()
    assert figure_jobs(1) == 1
    for bad in (0, -2, 1.5, "many", True):
        with pytest.raises(InputError, match=r"^jobs: must be a positive integer or 'auto'"):
            figure_jobs(bad)
