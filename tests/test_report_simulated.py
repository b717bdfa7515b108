"""Report on a record of the physical simulator: the ground truth is found, nothing invented."""

from __future__ import annotations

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


#: record length: at 60 s the resolution is 1/60 Hz and a ground-truth line explains a peak
#: within 0.25 bin (4.2 mHz); the ground truth of this record is dense (about 9 intermodulation
#: lines per Hz), so a shorter record lets chance explain peaks (54 % of random frequencies
#: fall on a line at 10 s, 21 % at 60 s: see the control below)
DURATION_S = 60.0


@pytest.fixture(scope="module")
def record():
    return simulate("srikanth2016", DURATION_S, 2048.0, 1)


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


def _chance_coverage(gt, tol_hz, f_max_hz, n=20000):
    """Fraction of random frequencies (uniform on 1 Hz .. f_max) within tol of a line."""
    use = gt["excited"].astype(bool) & gt["below_nyquist"].astype(bool) & (gt["kind"] != "natural")
    f = np.sort(gt.loc[use, "frequency_hz"].to_numpy(float))
    x = np.random.default_rng(0).uniform(1.0, f_max_hz, n)
    i = np.clip(np.searchsorted(f, x), 1, len(f) - 1)
    return float(np.mean(np.minimum(np.abs(f[i] - x), np.abs(f[i - 1] - x)) <= tol_hz))


def test_confident_peaks_are_explained_far_beyond_chance(report):
    """No confident line is invented: the ground truth (mesh harmonics, their products up to
    order 44, load-modulation sidebands, rotor nP, gust) and the kinematic table explain the
    confident peaks, far more often than chance would.

    Control: a random frequency falls within the report's ground-truth tolerance of some
    line with probability ``coverage`` (21 % for this record); 563 of the 565 confident peaks
    (99.6 %) are explained or natural-frequency candidates when written (the modulation-skirt
    peaks among them: :func:`test_modulation_skirts_are_explained_by_the_lobes_not_by_chance`).
    Any left must lie
    within 0.25 Hz of an explained carrier at least 10 dB stronger, with at most one
    exception: 653.129 Hz (stage3.mesh.2x + 0.088 Hz, 0.55 bin from the 0.097 Hz lobe) is;
    854.021 Hz, 31 mHz from the product 5 f_1 + 3 f_3 - 3 f_2 whose own peak is not
    resolved, is not."""
    t = report.identified
    thr = report.confidence_threshold
    conf = t[t["confidence"] >= thr]
    explained = conf[conf["category"] == "matched"]
    left = conf[(conf["category"] == "unexplained") & conf["ground_truth_name"].isna()]
    coverage = _chance_coverage(report.ground_truth, 0.25 / DURATION_S, 1024.0)
    left_frac = len(left) / len(conf)
    print(f"confident {len(conf)}, explained {len(explained)}, left {len(left)} "
          f"({left_frac:.1%}); chance coverage {coverage:.1%}")
    assert len(conf) >= 400
    assert coverage <= 0.25                      # the ground truth is not a blanket
    # explained by chance alone, 1 - coverage (79 %) would be left; 0.4 % is
    assert left_frac <= 0.01 and left_frac <= 0.05 * (1.0 - coverage)
    skirt = []
    for r in left.itertuples():
        same = explained[explained["channel"] == r.channel]
        near = same[(same["frequency_hz"] - r.frequency_hz).abs() <= 0.25]
        skirt.append(bool(len(near)) and near["amplitude"].max() >= 10 ** (10 / 20) * r.amplitude)
    other = left.loc[~np.array(skirt, dtype=bool), ["channel", "frequency_hz"]]
    print("left, not next to a stronger explained carrier:", other.to_dict("records"))
    assert len(other) <= max(1, 0.1 * len(left)), other


def test_modulation_skirts_are_explained_by_the_lobes_not_by_chance(report, record):
    """A peak in an explained carrier's skirt is a sideband when its offset is a lobe of the
    record's torque transient (within half a bin) and its level re the carrier is that
    lobe's level (within 3 dB). With the lobe offsets scaled by a wrong factor the same rule
    explains far fewer peaks: the match carries information (15 with the true lobes, 0-4
    with factors 0.73 / 0.85 / 1.21 / 1.37 when written)."""
    from cmtools.report._identify import _explain_skirts

    t = report.identified
    is_skirt = t["also_matches"].fillna("").str.startswith("modulation skirt")
    # the skirt peaks seen here: levels agree with the lobes to 3 dB by construction; check
    # the offsets and that they are weak next to their carrier (30-60 dB)
    assert is_skirt.sum() >= 10
    rel = t.loc[is_skirt, "also_matches"].str.extract(r": (-?[\d.]+) dB re the carrier")[0]
    assert rel.astype(float).between(-60, -30).all()
    base = t.copy()
    base.loc[is_skirt, ["category", "match_name", "match_kind", "ground_truth_name",
                        "also_matches"]] = ["unexplained", None, None, None, None]
    gt = record.ground_truth
    lobes = gt[gt["name"].str.startswith("load.lobe")]
    res = 1.0 / DURATION_S

    def n_explained(scale):
        trial = base.copy()
        _explain_skirts(trial, lobes.assign(frequency_hz=lobes["frequency_hz"] * scale), res)
        return int(trial["also_matches"].fillna("").str.startswith("modulation skirt").sum())

    true = n_explained(1.0)
    wrong = [n_explained(s) for s in (0.73, 0.85, 1.21, 1.37)]
    print(f"skirt peaks explained: {true} with the lobes, {wrong} with wrong offsets")
    assert true == is_skirt.sum()
    assert max(wrong) <= true / 3
