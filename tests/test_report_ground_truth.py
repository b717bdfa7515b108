"""The report's ground-truth helpers: chance coverage and unresolved line pairs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cmtools.report._identify import ground_truth_coverage, note_unresolved


def _gt(freqs, kind="intermodulation"):
    return pd.DataFrame({"name": [f"l{k}" for k in range(len(freqs))], "kind": kind,
                         "frequency_hz": freqs, "below_nyquist": True, "excited": True})


def test_coverage_of_evenly_spaced_lines_is_twice_the_tolerance_over_the_spacing():
    gt = _gt(np.arange(0.5, 100.0, 1.0))                   # a line every 1 Hz
    assert ground_truth_coverage(gt, tolerance_hz=0.1, f_max_hz=100.0) == pytest.approx(0.2)
    # overlapping windows are counted once: tolerance 0.6 covers everything
    assert ground_truth_coverage(gt, tolerance_hz=0.6, f_max_hz=100.0) == pytest.approx(1.0)
    # natural frequencies and lines not in the record do not count
    other = pd.concat([gt, _gt([10.0], kind="natural")], ignore_index=True)
    other.loc[0, "excited"] = False
    assert ground_truth_coverage(other, tolerance_hz=0.1, f_max_hz=100.0) == pytest.approx(0.198)


def test_unresolved_pair_is_noted_and_the_peak_stays_unexplained():
    res = 0.1
    gt = _gt([50.00, 50.10, 70.00, 70.35])                  # 1 bin apart, 3.5 bins apart
    ident = pd.DataFrame({"frequency_hz": [50.05, 70.17], "category": "unexplained",
                          "ground_truth_name": None, "also_matches": None})
    note_unresolved(ident, gt, resolution_hz=res)
    first = ident.at[0, "also_matches"]
    assert first.startswith("unresolved: ground-truth lines l0 (50.0000 Hz) and l1 (50.1000 Hz)")
    assert "1.00 bins apart" in first and "at least 20 s" in first     # 2 bins = 0.1 Hz
    assert ident.at[1, "also_matches"] is None                          # resolved pair
    assert (ident["category"] == "unexplained").all()
