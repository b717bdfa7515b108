"""identify(): peaks matched to the kinematic table; synthetic exact answers, real bearing
records, and the `cmtools identify` CLI."""

import json

import numpy as np
import pytest

from cmtools.analysis.identify import REPORTING_THRESHOLD, identify
from cmtools.drivetrain import load_drivetrain
from cmtools.kinematics import frequency_table
from cmtools.records import Channel, Record, read_record

FS = 5000.0
RPM = 1790.0
PUT_IN = {"shaft3.1x": 0.5, "stage2.mesh.1x": 1.0, "stage2.mesh.2x": 0.4, "stage3.mesh.1x": 0.8,
          "stage3.mesh.1x+1*shaft2.1x": 0.2, "stage3.mesh.1x-1*shaft2.1x": 0.2}
STRANGER_HZ = 777.7            # a tone no kinematic line explains
RESONANCE_HZ, ZETA = 1234.0, 0.02


def synthetic(seconds=20.0, seed=0):
    dt = load_drivetrain("zhang2017-2mw")
    table = frequency_table(dt, RPM).set_index("name")
    n = int(FS * seconds)
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    x = 0.01 * rng.standard_normal(n)
    for name, a in PUT_IN.items():
        x += a * np.sin(2 * np.pi * table.loc[name, "frequency_hz"] * t + rng.uniform(0, 6))
    x += 0.3 * np.sin(2 * np.pi * STRANGER_HZ * t)
    # a lightly damped mode driven by white noise (broad peak: natural-frequency candidate)
    import scipy.signal

    # digital resonator: poles r exp(+-j theta), theta = 2 pi f_n / fs, r = exp(-zeta w_n / fs)
    r, th = np.exp(-ZETA * 2 * np.pi * RESONANCE_HZ / FS), 2 * np.pi * RESONANCE_HZ / FS
    x += scipy.signal.lfilter([0.05], [1, -2 * r * np.cos(th), r * r], 0.2 * rng.standard_normal(n))
    return Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs_hz=FS,
                  metadata={"speed_rpm": RPM}), dt


@pytest.fixture(scope="module")
def synth():
    return synthetic()


@pytest.mark.parametrize("speed_error", [0.0, 0.015, -0.015])
def test_lines_put_in_are_matched_even_with_a_nominal_speed_1p5_percent_off(synth, speed_error):
    rec, dt = synth
    res = identify(rec, dt, speed_rpm=RPM * (1 + speed_error))
    m = res.matched.set_index("match")
    for name in PUT_IN:
        assert name in m.index, f"{name} not matched"
        assert m.loc[name, "confidence"] >= REPORTING_THRESHOLD
        assert abs(m.loc[name, "error_hz"]) < 2 * res.spectrum.resolution_hz
    # the speed is refined from the peaks to well below the tolerance
    assert res.details["speed_rpm_estimated"] == pytest.approx(RPM, rel=2e-4)
    # the stranger is listed as unexplained, not forced onto a line
    u = res.unexplained
    assert np.any(np.abs(u["frequency_hz"] - STRANGER_HZ) < 0.1)
    assert not np.any(np.abs(res.matched["frequency_hz"] - STRANGER_HZ) < 1.0)
    # nothing is claimed that was not put in (other than lines of the same families)
    assert set(res.matched["match"]) <= set(PUT_IN)


def test_resonance_is_a_natural_frequency_candidate_with_damping(synth):
    rec, dt = synth
    nf = identify(rec, dt).natural_frequency_candidates
    assert len(nf) >= 1
    i = int(np.argmin(np.abs(nf["frequency_hz"] - RESONANCE_HZ)))
    assert nf["frequency_hz"][i] == pytest.approx(RESONANCE_HZ, rel=0.01)
    assert nf["damping_ratio"][i] == pytest.approx(ZETA, rel=0.3)
    # the lines put in are not natural-frequency candidates
    for f in (139.9, 626.5, 777.7):
        assert not np.any(np.abs(nf["frequency_hz"] - f) < 5.0)


def test_families_and_tolerance(synth):
    rec, dt = synth
    res = identify(rec, dt)
    fam = res.harmonic_families.set_index("family")
    assert fam.loc["stage2.mesh", "harmonics"] == [1, 2]
    sb = res.sideband_families.set_index("carrier")
    assert sb.loc["stage3.mesh.1x", "orders"] == [-1, 1] and sb.loc["stage3.mesh.1x", "carrier_found"]
    # speed-locked lines matched within 1 bin + the refined speed's uncertainty (3 standard
    # errors of the fit, 10 ppm .. 0.2 %), and the true speed lies within that uncertainty
    locked = res.details["locked_tolerance"]
    assert 1e-5 <= locked <= 0.002
    assert abs(res.details["speed_rpm_estimated"] / RPM - 1) <= locked
    row = res.matched.set_index("match").loc["stage3.mesh.1x"]
    assert row["tolerance_hz"] == pytest.approx(np.hypot(res.spectrum.resolution_hz, locked * 626.5), rel=1e-3)


@pytest.mark.parametrize("method", ["wavelet", "order"])
def test_other_methods_find_the_meshes(synth, method):
    rec, dt = synth
    res = identify(rec, dt, method=method, speed_rpm=RPM * 1.01)
    found = set(res.matched["match"])
    assert {"stage2.mesh.1x", "stage3.mesh.1x"} <= found
    if method == "order":
        assert res.details["mean_speed_rpm"] == pytest.approx(RPM, rel=1e-3)


def test_identify_result_table_json_and_plot(synth):
    import matplotlib

    matplotlib.use("Agg")
    rec, dt = synth
    res = identify(rec, dt)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["method"] == "fft" and len(d["peaks"]) == len(res.peaks)
    assert {"frequency_hz", "amplitude", "match", "kind", "harmonic", "error_hz", "confidence"} <= set(d["peaks"][0])
    ax = res.plot(fmax_hz=1000)
    assert "Hz" in ax.get_xlabel() and "m/s^2" in ax.get_ylabel()
    assert any("stage2.mesh.1x" in t.get_text() for t in ax.texts)


def test_bad_input(synth):
    from cmtools.errors import InputError

    rec, dt = synth
    with pytest.raises(InputError, match="^method: "):
        identify(rec, dt, method="magic")
    with pytest.raises(InputError, match="hss/acceleration/y"):   # lists the channels
        identify(rec, dt, channel="nope")
    bare = Record([Channel("hss/acceleration/y", rec.channel("hss/acceleration/y").data,
                           "acceleration", "m/s^2")], fs_hz=FS)
    with pytest.raises(InputError, match="^speed_rpm: "):
        identify(bare, dt)


# -- real bearing records ---------------------------------------------------------------

CWRU_TOML = """
name = "CWRU bearing test stand (motor, no gearbox)"
reference = "rotor"
blades = 0
[shafts.rotor]
name = "motor"
[[bearings]]
name = "drive end"
key = "de"
shaft = "rotor"
rolling_elements = 9
element_diameter_mm = {d_de}
pitch_diameter_mm = {p_de}
contact_angle_deg = 0
[[bearings]]
name = "fan end"
key = "fe"
shaft = "rotor"
rolling_elements = 8
element_diameter_mm = {d_fe}
pitch_diameter_mm = {p_fe}
contact_angle_deg = 0
"""

MFPT_TOML = """
name = "MFPT bearing rig"
reference = "rotor"
blades = 0
[[bearings]]
name = "test bearing"
key = "test"
shaft = "rotor"
rolling_elements = 8
element_diameter_mm = {d}
pitch_diameter_mm = {p}
contact_angle_deg = 0
"""


@pytest.fixture(scope="module")
def rigs(shared_dir, tmp_path_factory):
    base = shared_dir / "datasets" / "real"
    cw = json.loads((base / "cwru_bearing" / "metadata.json").read_text())["bearings"]
    mf = json.loads((base / "mfpt_bearing" / "metadata.json").read_text())["bearings"]["MFPT_test_bearing"]
    d = tmp_path_factory.mktemp("rigs")
    (d / "cwru.toml").write_text(CWRU_TOML.format(
        d_de=cw["DE_6205"]["ball_diameter_in"] * 25.4, p_de=cw["DE_6205"]["pitch_diameter_in"] * 25.4,
        d_fe=cw["FE_6203"]["ball_diameter_in"] * 25.4, p_fe=cw["FE_6203"]["pitch_diameter_in"] * 25.4))
    (d / "mfpt.toml").write_text(MFPT_TOML.format(d=mf["ball_diameter_in"] * 25.4, p=mf["pitch_diameter_in"] * 25.4))
    return base, d / "cwru.toml", d / "mfpt.toml"


def strongest_bearing_match(res):
    b = res.matched[res.matched["kind"] == "bearing"]
    return None if b.empty else b.sort_values("amplitude", ascending=False).iloc[0]


@pytest.mark.parametrize("record,fs,channel,line", [
    ("12k_Drive_End_IR007_0_105.mat", 12000.0, "de/acceleration", "de.bpfi"),
    ("12k_Drive_End_OR007at6_0_130.mat", 12000.0, "de/acceleration", "de.bpfo"),
    ("12k_Fan_End_OR007at6_0_294.mat", 12000.0, "fe/acceleration", "fe.bpfo"),
])
def test_cwru_faults_are_matched_to_the_right_bearing_line(rigs, record, fs, channel, line):
    base, cwru, _ = rigs
    rec = read_record(base / "cwru_bearing" / record, fs_hz=fs)
    res = identify(rec, cwru, channel=channel, method="envelope")
    top = strongest_bearing_match(res)
    # the strongest bearing line belongs to the fault's family (in the squared envelope the
    # 2x of an outer-race fault can top its 1x); its 1x and 2x are both explained
    assert top is not None and top["family"] == line
    m = res.matched.set_index("match")
    assert abs(m.loc[line, "error_hz"]) / m.loc[line, "line_frequency_hz"] < 0.01
    assert m.loc[line, "confidence"] > 0.9
    assert f"{line}.2x" in m.index
    fam = res.bearing_families.set_index("family")
    assert {1, 2} <= set(fam.loc[line, "harmonics"]) and abs(fam.loc[line, "slip"]) < 0.02


def test_cwru_healthy_record_gives_no_bearing_match(rigs):
    base, cwru, _ = rigs
    rec = read_record(base / "cwru_bearing" / "normal_0_97.mat", fs_hz=48000.0)
    res = identify(rec, cwru, channel="de/acceleration", method="envelope")
    assert res.matched[res.matched["kind"].isin(["bearing"])].empty
    assert "motor.1x" in set(res.matched["match"])


@pytest.mark.parametrize("record,line", [("InnerRaceFault_vload_1.mat", "test.bpfi"),
                                         ("InnerRaceFault_vload_7.mat", "test.bpfi"),
                                         ("OuterRaceFault_vload_1.mat", "test.bpfo"),
                                         ("OuterRaceFault_vload_7.mat", "test.bpfo")])
def test_mfpt_faults_are_matched_at_the_nominal_speed(rigs, record, line):
    base, _, mfpt = rigs
    rec = read_record(base / "mfpt_bearing" / record)
    assert rec.metadata["speed_rpm"] == 1500.0        # nominal 25 Hz; the true rate is ~24.8 Hz
    res = identify(rec, mfpt, method="envelope")
    top = strongest_bearing_match(res)
    assert top is not None and top["family"] == line
    m = res.matched.set_index("match")
    assert abs(m.loc[line, "error_hz"]) / m.loc[line, "line_frequency_hz"] < 0.015


# -- CLI ---------------------------------------------------------------------------------

def test_cli_identify_table_and_json(synth, tmp_path, capsys):
    from cmtools.cli import main

    rec, _ = synth
    path = tmp_path / "synthetic.h5"
    rec.save(path)
    assert main(["identify", str(path), "--drivetrain", "zhang2017-2mw"]) == 0
    out = capsys.readouterr().out
    assert "stage3.mesh.1x" in out and "unexplained" in out
    assert main(["identify", str(path), "-d", "zhang2017-2mw", "--format", "json", "--speed", "1800"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert "stage2.mesh.1x" in {p["match"] for p in d["peaks"]}
    assert main(["identify", str(path), "-d", "zhang2017-2mw", "--channel", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "hss/acceleration/y" in err


# -- simulated seed-003 record (Srikanth & Sekhar 2016 setting) --------------------------

@pytest.fixture(scope="module")
def seed003_record():
    import warnings

    from cmtools.simulation import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # mesh harmonics above Nyquist: expected at 1 kHz
        return simulate("srikanth2016", 10.0, 1000.0, 1)


@pytest.mark.parametrize("channel,method", [("stage2.mesh/internal_torque", "fft"),
                                            ("gear3/acceleration/y", "wavelet")])
def test_seed003_mesh_frequencies_found(seed003_record, channel, method):
    """The printed GMFs 25.2 / 83.8 / 326.5 Hz: via FFT on the internal torque and via
    level-6 sym8 wavelet packets on gear3 vibration (seed 003's two routes)."""
    rec = seed003_record
    truth = rec.ground_truth.set_index("name")["frequency_hz"]
    res = identify(rec, "srikanth2016", channel=channel, method=method, level=6)
    m = res.matched.set_index("match")
    for name in ("stage1.mesh.1x", "stage2.mesh.1x", "stage3.mesh.1x"):
        assert name in m.index, f"{name} not found by {method} on {channel}"
        assert abs(m.loc[name, "frequency_hz"] - truth[name]) < res.spectrum.resolution_hz
        assert m.loc[name, "confidence"] > 0.8
    assert res.details["speed_rpm_estimated"] == pytest.approx(18.0, rel=1e-3)
    if method == "wavelet":
        assert res.details["packet_images_named"] > 0
        assert "stage1.mesh.10x" in m.index        # 252.0 Hz: not mistaken for stage2.mesh.3x


def test_intermodulation_products_are_named_as_combinations():
    dt = load_drivetrain("zhang2017-2mw")
    table = frequency_table(dt, RPM).set_index("name")["frequency_hz"]
    f2, f3 = table["stage1.mesh.1x"], table["stage3.mesh.1x"]
    n = int(FS * 20)
    t = np.arange(n) / FS
    x = np.sin(2 * np.pi * f2 * t) + np.sin(2 * np.pi * f3 * t) + 0.2 * np.sin(2 * np.pi * (f3 - f2) * t + 1)
    x += 0.2 * np.sin(2 * np.pi * (f3 + f2) * t) + 0.001 * np.random.default_rng(5).standard_normal(n)
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs_hz=FS,
                 metadata={"speed_rpm": RPM})
    res = identify(rec, dt)
    c = res.combinations.set_index("operation")
    assert c.loc["+", "combination_hz"] == pytest.approx(f2 + f3)
    assert {c.loc["+", "a"], c.loc["+", "b"]} == {"stage1.mesh.1x", "stage3.mesh.1x"}
    assert c.loc["-", "a"] == "stage3.mesh.1x" and c.loc["-", "b"] == "stage1.mesh.1x"
    assert abs(c.loc["-", "error_hz"]) < 0.5 * res.spectrum.resolution_hz


@pytest.mark.parametrize("level", [2, 3, 4])
def test_wavelet_node_spectra_name_every_folded_image_after_its_tone(level):
    """Two tones (50 and 123 Hz): the decimated packets fold them into other nodes
    (127, 75, 200, 373, 377, 12.5 Hz ... : +-f mod fs / 2^level). Every node-spectrum peak at
    a frequency the signal does not hold is named as the image of one of the two tones."""
    fs, n = 1000.0, 20000
    t = np.arange(n) / fs
    x = np.sin(2 * np.pi * 50 * t) + 0.7 * np.sin(2 * np.pi * 123 * t)
    x += 0.001 * np.random.default_rng(0).standard_normal(n)
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs_hz=fs,
                 metadata={"speed_rpm": RPM})
    res = identify(rec, "zhang2017-2mw", method="wavelet", level=level)
    p = res.peaks
    tone = (np.abs(p["frequency_hz"] - 50) < 0.2) | (np.abs(p["frequency_hz"] - 123) < 0.2)
    assert tone.sum() == 2
    others = p[~tone]
    assert len(others) >= 3
    period = fs / 2 ** level
    names = {50.0: set(res.matched.loc[np.abs(res.matched["frequency_hz"] - 50) < 0.2, "match"])}
    for r in others.itertuples():
        assert r.kind == "image" and r.explained, (r.frequency_hz, r.match)
        src = r.match.removeprefix("image:")
        f_src = 123.0 if src == "123.0000Hz" else 50.0
        assert src == "123.0000Hz" or src in names[50.0] | {"50.0000Hz"}
        folded = min(abs((r.frequency_hz - s * f_src) / period - round((r.frequency_hz - s * f_src) / period))
                     for s in (1, -1)) * period
        assert folded < 0.1, (r.frequency_hz, src)
