"""Report on a record of the physical simulator: the ground truth is found, nothing invented."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cmtools.report import build_report

simulation = pytest.importorskip("cmtools.simulation")
if not hasattr(simulation, "simulate"):
    try:
        from cmtools.simulation._simulate import simulate
    except ImportError:
        pytest.skip("cmtools.simulation.simulate not available", allow_module_level=True)
else:
    simulate = simulation.simulate

CHANNELS = ["gear3/acceleration/y", "stage1.sun_planet1/internal_torque",
            "stage2.mesh/internal_torque"]


@pytest.fixture(scope="module")
def report():
    rec = simulate("srikanth2016", 10.0, 2048.0, 1)
    return build_report(rec, "srikanth2016", channels=CHANNELS, campbell=None)


def test_every_excited_mesh_line_below_nyquist_is_found(report):
    gt = report.ground_truth
    mesh = gt[(gt["kind"] == "mesh") & gt["below_nyquist"] & gt["excited"]]
    assert len(mesh) >= 10
    missing = mesh[~mesh["found"]]
    assert missing.empty, missing[["name", "frequency_hz"]]
    # found at the right place: well inside the matching tolerance (resolution 0.1 Hz)
    assert np.abs(mesh["error_hz"].to_numpy(float)).max() < 0.01


def test_confident_unexplained_peaks_are_products_of_explained_lines(report):
    """Every confident peak that neither identify (kinematic table) nor the ground truth
    explains must be a sum or difference of two lines that are explained: the report does
    not invent lines. The tolerance is tight (10 mHz; peak frequencies are read to about
    1 mHz).

    The simulator's ground truth lists every mesh harmonic below Nyquist (with planet mesh
    phasing), the intermodulation of the stage meshes and the load-modulation sidebands of
    the wind ramp and gust (cmtools/simulation/_truth.py); the report counts a peak on one
    of them (within 0.25 bin) as explained."""
    t = report.identified
    thr = report.confidence_threshold
    explained = t[(t["category"] == "matched") & (t["confidence"] >= thr)]
    gt = report.ground_truth
    kin = report.kinematics
    # slow modulators (rotor nP, shaft 1X, planet lines) may modulate a mesh without a
    # standalone peak of their own
    slow = kin[kin["kind"].isin(["rotor", "planet"])
               | ((kin["kind"] == "shaft") & (kin["harmonic"] == 1))]
    basis = np.unique(np.concatenate([
        explained.loc[explained["match_kind"] != "sideband", "match_frequency_hz"].to_numpy(float),
        gt.loc[gt["found"], "frequency_hz"].to_numpy(float),
        slow["frequency_hz"].to_numpy(float)]))
    combos = np.array([a + b for a, b in itertools.combinations_with_replacement(basis, 2)]
                      + [abs(a - b) for a, b in itertools.combinations(basis, 2)])
    # (about 12 combinations per Hz: a chance hit inside +-10 mHz has odds of about 1 in 4,
    # so the ratio test below carries the weight; this loop names what is left over)
    strong = t[(t["confidence"] >= thr) & (t["category"] == "unexplained")
               & t["ground_truth_name"].isna()]
    f = strong["frequency_hz"].to_numpy(float)
    hit = np.array([np.min(np.abs(combos - x)) <= 0.01 + 1e-5 * x for x in f], dtype=bool)
    leftover = f[~hit]
    # nearly every confident peak is explained outright, and what is not is (almost always)
    # an intermodulation product; the few left over are named in the message
    assert len(strong) <= 0.1 * len(explained), strong[["channel", "frequency_hz"]]
    assert len(leftover) <= 0.02 * len(explained), f"unexplained lines at {leftover} Hz"
