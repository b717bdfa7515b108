"""identify() on rich spectra: chance coincidences with dense line combs are not reported as
explanations; mesh lines are; the shipped srikanth2016-table1 record names only lines its
ground truth, its low shaft orders or its matched carriers account for."""

import re
import warnings

import numpy as np
import pytest

from cmtools.analysis._coincidence import aliases, coincidence_probability
from cmtools.analysis.identify import REPORTING_THRESHOLD, identify
from cmtools.drivetrain import load_drivetrain
from cmtools.kinematics import frequency_table
from cmtools.records import Channel, Record, read_record

FS = 5000.0
SECONDS = 20.0                      # resolution 0.05 Hz (Hann, 1 bin)
RPM = 1790.0
MESHES = {"stage1.mesh.1x": 0.6, "stage2.mesh.1x": 1.0, "stage2.mesh.2x": 0.4, "stage3.mesh.1x": 0.8}


def _all_lines(dt):
    """A superset of the lines identify searches below Nyquist (every shaft harmonic to 50x,
    mesh harmonics to 20x, bearing lines to 3x, all sidebands)."""
    t = frequency_table(dt, RPM, shaft_harmonics=50, mesh_harmonics=20, bearing_harmonics=3)
    return t[(t["frequency_hz"] > 0) & (t["frequency_hz"] < FS / 2)]


def _tolerance(lines, resolution_hz):
    """identify's tolerance after speed refinement (0.2 % for speed-locked lines, 2 % for
    bearing lines, plus one bin)."""
    rel = np.where(lines["kind"].to_numpy() == "bearing", 0.02, 0.002)
    return np.hypot(resolution_hz, rel * lines["frequency_hz"].to_numpy(float))


def _record(tones, seed):
    n = int(FS * SECONDS)
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    x = 0.01 * rng.standard_normal(n)
    for f, a in tones:
        x += a * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs_hz=FS,
                  metadata={"speed_rpm": RPM})


def _between_lines(dt, n, seed, margin=3.0):
    """n random frequencies (20 Hz to 2 kHz) farther than ``margin`` tolerances from every line."""
    lines = _all_lines(dt)
    lf = lines["frequency_hz"].to_numpy(float)
    tol = _tolerance(lines, 1.0 / SECONDS)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        f = rng.uniform(20.0, 2000.0)
        if np.all(np.abs(lf - f) > margin * tol) and all(abs(f - g) > 2.0 for g in out):
            out.append(f)
    return np.array(out)


def _matched_near(res, f_hz, bins=2.0):
    m = res.matched
    return m[np.abs(m["frequency_hz"] - f_hz) <= bins * res.spectrum.resolution_hz]


@pytest.mark.parametrize("seed", [1, 2])
def test_random_tones_between_lines_stay_unexplained_and_the_meshes_are_matched(seed):
    dt = load_drivetrain("zhang2017-2mw")
    table = frequency_table(dt, RPM).set_index("name")["frequency_hz"]
    rng = np.random.default_rng(100 + seed)
    strangers = _between_lines(dt, 25, seed)
    tones = [(table[n], a) for n, a in MESHES.items()]
    tones += [(f, a) for f, a in zip(strangers, rng.uniform(0.2, 1.0, len(strangers)))]
    res = identify(_record(tones, seed), dt)
    m = res.matched.set_index("match")
    for name in MESHES:
        assert name in m.index, f"{name} not matched; matched: {sorted(m.index)}"
        assert m.loc[name, "confidence"] >= REPORTING_THRESHOLD
        assert abs(m.loc[name, "error_hz"]) < 2 * res.spectrum.resolution_hz
    assert res.details["speed_rpm_estimated"] == pytest.approx(RPM, rel=2e-4)
    claimed = [(f, _matched_near(res, f)["match"].tolist()) for f in strangers]
    claimed = [(round(f, 2), names) for f, names in claimed if names]
    assert not claimed, f"{len(claimed)} of {len(strangers)} random tones explained: {claimed}"
    # every random tone is found as a peak and listed as unexplained
    u = res.unexplained["frequency_hz"].to_numpy(float)
    assert all(np.min(np.abs(u - f)) <= 2 * res.spectrum.resolution_hz for f in strangers)


def _isolated(dt, kind, min_order, n):
    """Lines of a kind with order >= min_order that no other line is near (3 tolerances)."""
    lines = _all_lines(dt).reset_index(drop=True)
    lf = lines["frequency_hz"].to_numpy(float)
    tol = _tolerance(lines, 1.0 / SECONDS)
    out = []
    for j, r in lines.iterrows():
        if r["kind"] != kind or int(r["harmonic"]) < min_order or not 20 < r["frequency_hz"] < 2000:
            continue
        others = np.delete(np.arange(len(lf)), j)
        if np.all(np.abs(lf[others] - lf[j]) > 3 * np.maximum(tol[others], tol[j])):
            out.append((r["name"], lf[j]))
    rng = np.random.default_rng(7)
    pick = rng.choice(len(out), size=min(n, len(out)), replace=False)
    return [out[i] for i in sorted(pick)]


def test_tones_on_isolated_high_shaft_harmonics_and_orphan_sidebands_are_not_explained():
    """A tone exactly on the 17th order of a shaft whose 1x and 2x are absent is a chance
    hit of the harmonic comb (the old identify named it with confidence ~0.9); so is a
    tone on a sideband whose carrier is absent. Both stay unexplained, with their line kept
    as a tentative name of low confidence."""
    dt = load_drivetrain("zhang2017-2mw")
    table = frequency_table(dt, RPM).set_index("name")["frequency_hz"]
    high = _isolated(dt, "shaft", 6, 6)
    assert len(high) >= 4
    orphan = [(n, f) for n, f in _isolated(dt, "sideband", 1, 20) if n.startswith("stage1.mesh.2x")][:2]
    assert orphan, "no isolated sideband of stage1.mesh.2x"
    tones = [(table[n], a) for n, a in MESHES.items()] + [(f, 0.5) for _, f in high + orphan]
    res = identify(_record(tones, 3), dt)
    assert {"stage1.mesh.1x", "stage2.mesh.1x", "stage3.mesh.1x"} <= set(res.matched["match"])
    for name, f in high + orphan:
        assert _matched_near(res, f).empty, f"{name} at {f:.2f} Hz reported as explained"
        row = res.peaks.iloc[int(np.argmin(np.abs(res.peaks["frequency_hz"] - f)))]
        assert abs(row["frequency_hz"] - f) < 2 * res.spectrum.resolution_hz     # it was detected
        # its tentative name: its line, or a combination tone of a family that chance explains
        # as well (not evident: 4 meshes and 25 tones are no evidence of intermodulation)
        assert row["match"] == name or row["kind"] == "combination", row["match"]
        assert row["confidence"] < 0.5 * REPORTING_THRESHOLD
    fam = res.family_evidence
    comb = fam[fam["family"].str.contains("*", regex=False)]
    assert len(comb) and not comb["evident"].any(), comb


def test_a_harmonic_comb_with_its_fundamental_is_explained():
    """Positive control: shaft3 1x-8x (looseness-like comb) are all explained, with family
    support, and 8x is named shaft3.8x."""
    dt = load_drivetrain("zhang2017-2mw")
    table = frequency_table(dt, RPM, shaft_harmonics=8).set_index("name")["frequency_hz"]
    comb = [(table[f"shaft3.{h}x"], 0.8 / h) for h in range(1, 9)]
    res = identify(_record([(table["stage2.mesh.1x"], 1.0)] + comb, 4), dt)
    m = res.matched.set_index("match")
    for h in range(1, 9):
        name = f"shaft3.{h}x"
        assert name in m.index, f"{name} not explained; matched: {sorted(m.index)}"
        assert m.loc[name, "family_support"] == 2
        assert m.loc[name, "confidence"] > 0.8


def test_coincidence_probability_of_a_uniform_comb_is_its_covered_fraction():
    """Comb of spacing d with tolerance t: a random frequency lies within t of a line with
    probability 2 t / d; the Poisson form gives 1 - exp(-2 t / d)."""
    d, t = 1.5, 0.06
    f = d * np.arange(1, 400)
    p = coincidence_probability(f, np.full(len(f), t), ["shaft"] * len(f))
    mid = (f > 300) & (f < 540)     # window +-10 % holds 40-54 lines: +-1 line is <= 2.5 %
    np.testing.assert_allclose(p[mid], 1 - np.exp(-2 * t / d), rtol=0.03)
    # one isolated line: its own window only, t / W with W = max(0.1 f, 20 t)
    q = coincidence_probability([300.0], [0.5], ["mesh"])
    assert q[0] == pytest.approx(1 - np.exp(-1.0 / 60.0), rel=1e-9)
    # kinds are separate groups; shaft, rotor and planet lines are one (two lines: twice the cover)
    r = coincidence_probability([100.0, 100.1, 100.2], [0.1] * 3, ["mesh", "shaft", "planet"])
    assert r[0] == pytest.approx(1 - np.exp(-0.2 / 20.0), rel=1e-9)
    assert r[1] == pytest.approx(1 - np.exp(-0.4 / 20.02), rel=1e-9)
    assert r[2] == pytest.approx(1 - np.exp(-0.4 / 20.04), rel=1e-9)


def test_aliases_keep_the_line_with_the_highest_prior():
    f = np.array([326.5205741626794, 326.5205741626795, 0.9, 0.9, 50.0])
    prior = np.array([1.0, 0.01, 0.8, 1.0, 1.0])       # mesh, shaft 32x, planet pass, rotor 3P
    assert aliases(f, prior).tolist() == [False, True, True, False, False]


# -- the shipped simulated record ---------------------------------------------------------

SRIKANTH_CASES = [("gear3/angular_acceleration", "fft"), ("gear3/angular_acceleration", "wavelet"),
                  ("gear3/acceleration/y", "fft"), ("gear3/acceleration/y", "wavelet"),
                  ("stage1.sun_planet1/internal_torque", "fft"),
                  ("stage2.mesh/internal_torque", "fft"), ("stage3.mesh/internal_torque", "fft")]


@pytest.fixture(scope="module")
def table1():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_record("srikanth2016-table1")


def _in_truth(gt, name, f, tol):
    g = gt[gt["name"] == name]
    return bool(len(g)) and abs(float(g["frequency_hz"].iloc[0]) - f) <= tol


@pytest.mark.parametrize("channel,method", SRIKANTH_CASES)
def test_table1_explanations_are_ground_truth_low_orders_or_supported(table1, channel, method):
    """Every explained peak is (1) a ground-truth line (name, frequency within tolerance),
    (2) a shaft or rotor order <= 3, (3) a sideband whose carrier is explained, or (4) a
    harmonic of a mesh the ground truth lists and this result finds, or (5) a combination
    tone m f_a +- n f_b of two such meshes (the ground truth lists the simulator's inputs,
    the stiffness harmonics; their products are what a parametrically excited gear pair
    makes, and identify admits a product family only past its chance gate): the ground truth
    lists mesh harmonics to 10x only and leaves out the weak ones (stage2 3x, 6x, 9x of the
    rectangular stiffness), which the spectra hold at n x GMF. Before the coincidence
    rules, 66 explanations of these 7 spectra failed this (shaft3.27x, shaft1.30x,
    shaft2.29x, sidebands of absent carriers, ...)."""
    gt = table1.ground_truth
    res = identify(table1, "srikanth2016", channel=channel, method=method)
    m = res.matched
    found = set(m["match"])
    carrier = res.lines.drop_duplicates("name").set_index("name")["carrier"]
    truth_found = {r.match for r in m.itertuples() if _in_truth(gt, r.match, r.frequency_hz, r.tolerance_hz)}
    mesh_families = {re.sub(r"\.\d+x$", "", n) for n in truth_found if ".mesh." in n}
    bad = []
    for r in m.itertuples():
        if r.match in truth_found:
            continue
        if r.kind in ("shaft", "rotor") and r.harmonic <= 3:
            continue
        if r.kind == "sideband" and carrier.get(r.match) in found:
            continue
        if r.kind == "mesh" and re.sub(r"\.\d+x$", "", r.match) in mesh_families:
            continue
        if r.kind == "combination" and all(
                re.sub(r"\.\d+x$", "", part) in mesh_families
                for part in re.split(r"[+-]", r.match)):
            continue            # m f_a +- n f_b of two input stiffness harmonics this result finds
        if r.kind == "image":   # a packet artefact the record's own spectrum lacks, named
            continue            # after its source (test_analysis_identify: two-tone images)
        bad.append(f"{r.match} at {r.frequency_hz:.3f} Hz (confidence {r.confidence:.2f})")
    summary = (f"{channel} {method}: {len(m)} explained, {len(res.unexplained)} unexplained, "
               f"{len(truth_found)} ground-truth lines found, {len(bad)} not accounted for")
    assert not bad, summary + ": " + "; ".join(bad)
    # and it still finds the truth: the meshes of the channel's path and their harmonics
    assert len(truth_found) >= 6, summary
    if channel.endswith("internal_torque"):
        assert {"stage2.mesh.1x", "stage3.mesh.1x"} <= truth_found, summary


def test_confidence_follows_the_documented_formula():
    """Closed form of the module notes for one mesh family at 100 and 200 Hz (2 % tolerance,
    0.1 Hz resolution): alone, ``closeness * strength * (1 - p)``; with its 2x matched too,
    ``1 - (1 - closeness * strength * (1 - p1 p2)) * 2 ** -closeness`` when the 2x has the
    same relative error."""
    from types import SimpleNamespace

    import pandas as pd

    from cmtools.analysis.identify import match_peaks

    lines = pd.DataFrame({"name": ["stage9.mesh.1x", "stage9.mesh.2x"], "kind": ["mesh", "mesh"],
                          "harmonic": [1, 2], "frequency_hz": [100.0, 200.0], "carrier": [None, None]})

    def peaks(f, snr):
        n = len(f)
        return SimpleNamespace(frequency_hz=np.array(f), snr=np.array(snr), amplitude=np.ones(n),
                               damping_ratio=np.full(n, np.nan), tone_like=np.ones(n, bool))

    tol1, tol2 = np.hypot(0.1, 2.0), np.hypot(0.1, 4.0)
    # windows +-max(0.1 f, 20 tol) hold only the line itself
    p1 = 1 - np.exp(-2 * tol1 / (40 * tol1))
    p2 = 1 - np.exp(-2 * tol2 / (40 * tol2))
    close = np.exp(-2 * (0.5 / tol1) ** 2)
    strength = 1 - 0.5 * 6 / 24
    alone = match_peaks(peaks([100.5], [24.0]), lines, resolution_hz=0.1, min_snr=6.0)
    assert alone["confidence"][0] == pytest.approx(close * strength * (1 - p1), rel=1e-9)
    assert alone["p_coincidence"][0] == pytest.approx(p1, rel=1e-9) and alone["family_support"][0] == 0
    # the 2x 0.5 % high too (one speed error for the family)
    both = match_peaks(peaks([100.5, 201.0], [24.0, 60.0]), lines, resolution_hz=0.1, min_snr=6.0)
    row = both.set_index("match").loc["stage9.mesh.1x"]
    expect = 1 - (1 - close * strength * (1 - p1 * p2)) * 2.0 ** -close
    assert row["confidence"] == pytest.approx(expect, rel=1e-9)
    assert row["family_support"] == 1 and row["p_coincidence"] == pytest.approx(p1 * p2, rel=1e-9)
    # a 2x that disagrees by 1 % in relative error (> hypot(0.1 / 100, 0.1 / 200, 0.002)) is
    # no support: a family shares one speed
    apart = match_peaks(peaks([100.5, 199.0], [24.0, 60.0]), lines, resolution_hz=0.1, min_snr=6.0)
    row = apart.set_index("match").loc["stage9.mesh.1x"]
    assert row["family_support"] == 0
    assert row["confidence"] == pytest.approx(close * strength * (1 - p1), rel=1e-9)


def _comb_table(top, extra):
    import pandas as pd

    rows = [{"name": f"shaft7.{h}x", "kind": "shaft", "harmonic": h, "frequency_hz": 10.0 * h,
             "carrier": None, "modulation": None} for h in range(1, top + 1)]
    return pd.DataFrame(rows + extra)


def _peaks(f):
    from types import SimpleNamespace

    n = len(f)
    return SimpleNamespace(frequency_hz=np.asarray(f, float), snr=np.full(n, 100.0), amplitude=np.ones(n),
                           damping_ratio=np.full(n, np.nan), tone_like=np.ones(n, bool))


def test_the_plausible_line_names_a_peak_that_several_lines_fit():
    """(1) A peak that fits both a mesh and the 11th order of a shaft (0.05 Hz apart) is the
    mesh. (2) A peak that fits both the 12th order of a shaft whose comb 1x-11x is there and
    a sideband whose carrier is absent is the shaft order (the sideband is closer and has
    the higher prior: without the support rule it would win)."""
    from cmtools.analysis.identify import match_peaks

    opts = dict(resolution_hz=0.01, locked_tolerance=2e-4, min_snr=6.0)
    mesh = {"name": "stage9.mesh.1x", "kind": "mesh", "harmonic": 1, "frequency_hz": 110.05,
            "carrier": None, "modulation": None}
    t1 = _comb_table(11, [mesh])
    r1 = match_peaks(_peaks([10.0 * h for h in range(1, 11)] + [110.035]), t1, **opts)
    assert r1.set_index("frequency_hz").loc[110.035, "match"] == "stage9.mesh.1x"
    carrier = {**mesh, "frequency_hz": 110.04}
    side = {"name": "stage9.mesh.1x+1*shaft7.1x", "kind": "sideband", "harmonic": 1,
            "frequency_hz": 120.02, "carrier": "stage9.mesh.1x", "modulation": "shaft7.1x"}
    t2 = _comb_table(12, [carrier, side])
    r2 = match_peaks(_peaks([10.0 * h for h in range(1, 12)] + [120.012]), t2, **opts)
    row = r2.set_index("frequency_hz").loc[120.012]
    assert row["match"] == "shaft7.12x" and row["explained"] and row["family_support"] == 2
    # the same peak without the comb: the shaft order is unsupported, so is the sideband
    r3 = match_peaks(_peaks([120.012]), t2, **opts)
    assert not r3["explained"][0] and r3["confidence"][0] < 0.5 * REPORTING_THRESHOLD
