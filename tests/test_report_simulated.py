"""Report on a record of the physical simulator: identify names the peaks, the ground truth
only scores them (precision, recall, chance rate), and the report gives identify's verdict."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.analysis.identify import identify
from cmtools.report import build_report

# one worker builds the shared 60 s simulation (pytest -n: tests grouped by --dist loadgroup)
pytestmark = pytest.mark.xdist_group("srikanth_60s")

CHANNELS = ["gear3/acceleration/y", "stage1.sun_planet1/internal_torque",
            "stage2.mesh/internal_torque"]
#: record length: at 60 s the resolution is 1/60 Hz; a random frequency falls within 0.25 bin
#: of a ground-truth line 7 % of the time (42 % at 10 s), so precision means something
DURATION_S = 60.0


@pytest.fixture(scope="module")
def record(srikanth_60s):
    return srikanth_60s


@pytest.fixture(scope="module")
def report(record):
    return build_report(record, "srikanth2016", channels=CHANNELS, campbell=None)


def test_every_excited_mesh_line_below_nyquist_is_found(report):
    gt = report.ground_truth
    mesh = gt[(gt["kind"] == "mesh") & gt["below_nyquist"] & gt["excited"]]
    assert len(mesh) >= 10
    missing = mesh[~mesh["found"]]
    assert missing.empty, missing[["name", "frequency_hz"]]
    # found at the right place: well inside the matching tolerance (resolution 1/60 Hz)
    assert np.abs(mesh["error_hz"].to_numpy(float)).max() < 0.002


def test_the_ground_truth_scores_precision_far_beyond_chance(report):
    """identify's explained peaks that name a line fall on the simulator's inputs (its 80-row
    ground truth: mesh stiffness harmonics, rotor nP, modes) or on the families those inputs
    predict (sums and differences of two mesh lines, :func:`family_lines`) far more often than
    random frequencies do. Measured: 344 of 401 line claims (0.858; 136 more peaks are load
    skirts, which the truth does not list) against a chance rate of 0.0048 for that family
    set at the matching tolerance; on the inputs alone 0.232 against 0.0003. The claims left
    are products of three lines and sidebands, which the two-line family model does not
    predict. Recall over the input lines (mesh, rotor, shaft) 0.97."""
    s = report.identification_score
    assert s["line_claims"] >= 300
    assert s["chance_rate"] <= 0.10
    assert s["precision"] >= 0.8
    assert s["precision"] >= 50 * s["chance_rate"]
    assert s["precision_inputs"] >= 50 * s["chance_rate_inputs"]
    assert s["recall"] >= 0.9


def test_removing_the_ground_truth_changes_no_name_and_no_confidence(record, report):
    bare = record._replace(list(record.channels))
    bare.ground_truth = None
    assert bare.ground_truth is None
    t0 = report.identified.drop(columns=["ground_truth_name", "also_matches"])
    t1 = build_report(bare, "srikanth2016", channels=CHANNELS, campbell=None).identified
    t1 = t1.drop(columns=["ground_truth_name", "also_matches"])
    assert report.identification_score is not None
    assert t0.equals(t1)


def test_one_verdict_identify_and_the_report_list_the_same_explained_peaks(record, report):
    for ch in CHANNELS:
        res = identify(record, "srikanth2016", channel=ch, max_peaks=200,
                       band_hz=None if False else _band(report, ch))
        a = res.matched.sort_values("frequency_hz")
        r = report.identified
        b = r[(r["channel"] == ch) & (r["category"] == "matched")].sort_values("frequency_hz")
        assert list(a["match"]) == list(b["match"]), ch
        np.testing.assert_array_equal(a["confidence"].to_numpy(float),
                                      b["confidence"].to_numpy(float))


def _band(report, ch):
    """The report's search band (identify's argument) for one channel, from its provenance."""
    from cmtools.report._build import _search_band

    rec = report.record
    return _search_band(rec["n_samples"], rec["fs_hz"])


def test_load_skirts_follow_the_load_channel_not_chance(record):
    """A peak next to explained carriers is their load-modulation skirt when the carriers'
    complex spectra times the load's modulation spectrum W reproduce its bins
    (cmtools.analysis._skirt); identify uses the record's own load channel (here the
    generator torque of a field-like record). With W's frequency axis scaled by a wrong
    factor the same rule explains at most a fifth as many peaks."""
    from cmtools.analysis._skirt import ModulationSpectrum, explain_skirts, is_skirt
    from cmtools.records import Record

    keep = [record.channel(n) for n in ("gear3/acceleration/y", "rotor/speed", "generator/torque")]
    field = Record(keep, record.fs_hz)
    res = identify(field, "srikanth2016", channel="gear3/acceleration/y", max_peaks=300)
    assert res.details["load_channel"] == "generator/torque"
    skirt = is_skirt(res.peaks["match"])
    n_true = int((skirt & res.peaks["explained"]).sum())
    base = res.peaks.copy()
    base.loc[skirt, ["match", "kind", "confidence", "explained"]] = [None, None, 0.0, False]
    true_w = ModulationSpectrum.from_record(field)

    class Scaled:
        def __init__(self, s):
            self.s, self.reach_hz, self.channel = s, true_w.reach_hz, "scaled"

        def __call__(self, nu):
            return true_w(np.asarray(nu) * self.s)

        def window_kernel(self, nu):
            return true_w.window_kernel(nu)

    x = field.channel("gear3/acceleration/y").data
    wrong = []
    for s in (0.73, 0.85, 1.21, 1.37):
        trial = base.copy()
        explain_skirts(trial, x, res.spectrum, Scaled(s))
        wrong.append(int((is_skirt(trial["match"]) & trial["explained"]).sum()))
    print(f"skirt peaks explained: {n_true} with the load's W, {wrong} with scaled ones")
    assert n_true >= 10
    assert max(wrong) <= n_true / 5
