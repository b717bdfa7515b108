"""Report on a record of the physical simulator: the ground truth is found, nothing invented."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.report import build_report

import cmtools.simulation as simulation  # noqa: E402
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
#: lines per Hz), so a shorter record lets chance explain peaks (42 % of random frequencies
#: fall on a line at 10 s, 7 % at 60 s: see the control below)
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
    """No confident line is invented and none is left: the ground truth (mesh harmonics,
    their products, rotor nP, gust, torque-transient lobes), the kinematic table and the
    load-modulation skirts of explained lines explain every confident peak.

    Control: a random frequency falls within the report's ground-truth tolerance of some
    line with probability ``coverage`` (7 % for this record); explained by chance alone,
    93 % of the peaks would be left. 566 confident peaks, 0 left when written; the skirt
    rule is checked against wrong modulations and injected tones below."""
    t = report.identified
    thr = report.confidence_threshold
    conf = t[t["confidence"] >= thr]
    left = conf[(conf["category"] == "unexplained") & conf["ground_truth_name"].isna()]
    coverage = _chance_coverage(report.ground_truth, 0.25 / DURATION_S, 1024.0)
    print(f"confident {len(conf)}, left {len(left)}; chance coverage {coverage:.1%}")
    assert len(conf) >= 400
    assert coverage <= 0.10                      # the ground truth is not a blanket
    assert left.empty, left[["channel", "frequency_hz", "amplitude"]].to_dict("records")


def _skirt_rows(t):
    return t["also_matches"].fillna("").str.contains("modulation skirt")


def test_modulation_skirts_follow_the_torque_not_chance(report, record):
    """A peak next to an explained carrier is its load-modulation skirt when the carriers'
    complex spectra times the record torque's modulation spectrum W reproduce the bins
    around it (cmtools.report._skirt). With W's frequency axis scaled by a wrong factor
    (even by 7 %) the same rule explains nothing: 96 peaks with the true W, 0
    with factors 0.73 / 0.85 / 0.93 / 1.07 / 1.21 / 1.37 when written."""
    from cmtools.report._identify import modulated_lines
    from cmtools.report._skirt import ModulationSpectrum, explain_skirts

    t = report.identified
    is_skirt = _skirt_rows(t)
    assert is_skirt.sum() >= 10
    base = t.copy()
    base.loc[is_skirt, ["category", "match_name", "match_kind", "ground_truth_name",
                        "also_matches"]] = ["unexplained", None, None, None, None]
    true_w = ModulationSpectrum.from_record(record)

    class Scaled:
        def __init__(self, s):
            self.s, self.reach_hz = s, true_w.reach_hz

        def __call__(self, nu):
            return true_w(np.asarray(nu) * self.s)

        def window_kernel(self, nu):
            return true_w.window_kernel(nu)

    def n_explained(w):
        n = 0
        for cs in report.spectra:
            trial = base[base["channel"] == cs.channel].copy()
            explain_skirts(trial, record.channel(cs.channel).data, cs.spectrum, w,
                           lines=modulated_lines(record.ground_truth))
            n += int(_skirt_rows(trial).sum())
        return n

    true = n_explained(true_w)
    wrong = [n_explained(Scaled(s)) for s in (0.73, 0.85, 0.93, 1.07, 1.21, 1.37)]
    print(f"skirt peaks explained: {true} with the torque's W, {wrong} with scaled ones")
    assert true == is_skirt.sum()
    assert max(wrong) <= true / 5


def test_injected_unknown_tones_stay_unexplained(record, report):
    """Tones that the model does not make, added to a simulated channel, are reported as
    unexplained; the ground truth explains them at its chance rate, the skirt rule never.
    20 tones at random frequencies (300 x the local floor) and 25 in the skirts of the 25
    strongest explained lines (0.05-0.4 Hz off, 35 dB under them). When written: 29 of
    the 45 confident, 1 on a ground-truth line (3 %; the chance coverage is 7 %), 0
    taken for a skirt."""
    from cmtools.analysis.spectrum import amplitude_spectrum
    from cmtools.records import Channel

    name = "gear3/acceleration/y"
    ch = record.channel(name)
    x = ch.data.astype(float).copy()
    fs = record.fs_hz
    s = amplitude_spectrum(x, fs, window="hann")
    rng = np.random.default_rng(7)
    t0 = report.identified
    car = t0[(t0["channel"] == name) & (t0["category"] == "matched")
             & (t0["match_kind"] != "sideband")].nlargest(25, "amplitude")
    f_rand = rng.uniform(5.0, 1000.0, 20)
    a_rand = [300 * np.median(s.values[np.abs(s.frequency_hz - f) < 2.0]) for f in f_rand]
    f_skirt = car["frequency_hz"].to_numpy() + rng.uniform(0.05, 0.4, 25) * rng.choice([-1, 1], 25)
    a_skirt = car["amplitude"].to_numpy() * 10 ** (-35 / 20)
    t = np.arange(x.size) / fs
    for f, a in zip(np.r_[f_rand, f_skirt], np.r_[a_rand, a_skirt]):
        x += a * np.cos(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    rec2 = record._replace([Channel(name, x, quantity=ch.quantity)]
                           + [record.channel(c) for c in record.names if c != name])
    tb = build_report(rec2, "srikanth2016", channels=[name], campbell=None,
                      max_peaks=600).identified
    found, by_skirt, by_truth = 0, 0, 0
    for f in np.r_[f_rand, f_skirt]:
        row = tb[(tb["frequency_hz"] - f).abs() <= 0.5 * s.bin_width_hz]
        if not len(row) or row["confidence"].iloc[0] < report.confidence_threshold:
            continue
        found += 1
        note = str(row["also_matches"].iloc[0])
        by_skirt += "modulation skirt" in note
        by_truth += row["category"].iloc[0] != "unexplained" and "modulation skirt" not in note
    print(f"injected: {found} of 45 confident, {by_truth} on a ground-truth line, "
          f"{by_skirt} taken for a skirt")
    assert found >= 20
    assert by_skirt == 0
    assert by_truth <= 0.2 * found             # chance coverage 7 %


def test_broad_skirt_peaks_are_not_taken_for_modes():
    """In a 30 s record the wind transient gives every mesh line broad shoulders at about
    +-0.14 Hz (27 dB under it). Broad, they passed for natural-frequency candidates by their
    width (44 in the rotor's angular acceleration, 542 over the report's channels); the skirt
    rule reproduces them from the carrier and the torque, so they are the line's skirt:
    70 explained, 7 broad candidates left when written."""
    with pytest.warns(simulation.SimulationWarning, match="above the output Nyquist"):
        rec = simulate("srikanth2016", 30.0, 1000.0, 1)
    t = build_report(rec, "srikanth2016", channels=["rotor/angular_acceleration"],
                     campbell=None).identified
    skirt = _skirt_rows(t)
    broad = (t["category"] == "natural_candidate") & t["natural_frequency_hz"].isna()
    print(f"30 s, rotor: {int(skirt.sum())} skirt peaks, {int(broad.sum())} broad candidates")
    assert skirt.sum() >= 30
    assert broad.sum() <= 12
    # the shoulders of the 25.2 Hz line are among them
    near = t[skirt & ((t["frequency_hz"] - 25.2).abs().between(0.1, 0.2))]
    assert len(near) == 2
