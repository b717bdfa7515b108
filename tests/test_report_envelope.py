"""The bearing path in the report: identify returns the envelope result of every vibration
channel of a drivetrain with bearings (``Identification.envelope``), the report draws it in
the channel's folded section and report.json carries a compact ``spectra[].envelope``.

The signals are built here, not by the simulator: a one-stage gearbox described in TOML
(generator bearing with 6205 geometry), outer-race impacts with 1.5 % rolling slip through a
3 kHz housing resonance next to the gear mesh tone at 5x the bearing signal's RMS, white noise
of the bearing signal's RMS; the healthy control rings the resonance with noise instead."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cmtools.analysis import identify
from cmtools.records import Channel, Record
from cmtools.report import build_report, load_schema, write_report

FS = 12_000.0
SECONDS = 5.0
GEN_RPM = 1500.0              # generator (reference) shaft: 25 Hz
PINION, GEAR = 23, 61         # mesh = 23 x 25 Hz = 575 Hz
BALLS, D_BALL, D_PITCH = 9, 7.94, 39.04
SLIP = 0.015
RESONANCE_HZ, ZETA = 3000.0, 0.04
SHAFT_HZ = GEN_RPM / 60.0
#: closed form, contact angle 0: BPFO = n/2 (1 - d/D) f_r (independent of cmtools.kinematics)
BPFO_HZ = BALLS / 2 * (1 - D_BALL / D_PITCH) * SHAFT_HZ
MESH_HZ = PINION * SHAFT_HZ

TOML = f"""
name = "one-stage test gearbox"
reference = "generator"
blades = 3
[operating]
speed_rpm = {{ cut_in = 1000, rated = 1500, cut_out = 1600 }}
[[stages]]
type = "parallel"
gear = {GEAR}
pinion = {PINION}
[[bearings]]
name = "generator drive end"
key = "gen_de"
shaft = "generator"
rolling_elements = {BALLS}
element_diameter_mm = {D_BALL}
pitch_diameter_mm = {D_PITCH}
contact_angle_deg = 0
"""


def _signal(faulty: bool, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(FS * SECONDS)
    t = np.arange(n) / FS
    w = 2 * np.pi * RESONANCE_HZ
    if faulty:
        rate = BPFO_HZ * (1 - SLIP)
        times = np.cumsum(rng.normal(1.0, 0.005, int(SECONDS * rate) + 5) / rate)
        tb = np.arange(int(0.01 * FS)) / FS
        burst = np.exp(-ZETA * w * tb) * np.sin(w * np.sqrt(1 - ZETA ** 2) * tb)
        x = np.zeros(n)
        for t0 in times[times < SECONDS - 0.02]:
            i = int(round(t0 * FS))
            x[i:i + burst.size] += burst[:n - i]
    else:
        import scipy.signal

        r = np.exp(-ZETA * w / FS)
        x = scipy.signal.lfilter([1.0], [1, -2 * r * np.cos(w / FS), r * r], rng.standard_normal(n))
    x /= np.sqrt(np.mean(x ** 2))                                  # bearing signal RMS 1
    x += 5.0 * np.sqrt(2) * np.sin(2 * np.pi * MESH_HZ * t)       # mesh tone RMS 5
    return x + rng.standard_normal(n)                             # white noise RMS 1


@pytest.fixture(scope="module")
def drivetrain(tmp_path_factory):
    path = tmp_path_factory.mktemp("dt") / "gearbox.toml"
    path.write_text(TOML)
    return str(path)


def _record(faulty: bool, seed: int = 4) -> Record:
    ch = Channel("gen/acceleration/y", _signal(faulty, seed), "acceleration", "m/s^2")
    return Record([ch], FS, metadata={"speed_rpm": GEN_RPM})


@pytest.fixture(scope="module")
def faulty_report(drivetrain, tmp_path_factory):
    rep = build_report(_record(True), drivetrain, campbell=None)
    out = write_report(rep, tmp_path_factory.mktemp("rep") / "faulty")
    return rep, out


def test_report_json_names_bpfo_and_its_2x_with_the_slip(faulty_report):
    import jsonschema

    rep, out = faulty_report
    data = json.loads((out / "report.json").read_text())
    jsonschema.validate(data, load_schema(), cls=jsonschema.Draft202012Validator)
    env = data["spectra"][0]["envelope"]
    lo, hi = env["band_hz"]
    assert env["band_source"] == "kurtogram" and lo <= RESONANCE_HZ <= hi
    assert env["prewhitened"] is False
    (b,) = env["bearings"]
    assert b["bearing"] == "gen_de"
    assert b["defect_frequencies_hz"]["bpfo"] == pytest.approx(BPFO_HZ, rel=1e-9)
    fams = {f["family"]: f for f in b["families"]}
    assert set(fams) == {"gen_de.bpfo"}, sorted(fams)      # no other defect claimed
    f = fams["gen_de.bpfo"]
    # one slip per family, fitted: the impacts were put in 1.5 % under the nominal rate
    # (0.5 % interval jitter; the resolution 0.2 Hz is 0.2 % of BPFO)
    assert f["slip"] == pytest.approx(SLIP, abs=0.004)
    lines = {ln["match"]: ln for ln in f["lines"]}
    assert {"gen_de.bpfo", "gen_de.bpfo.2x"} <= set(lines)
    for k, name in ((1, "gen_de.bpfo"), (2, "gen_de.bpfo.2x")):
        assert lines[name]["frequency_hz"] == pytest.approx(k * BPFO_HZ * (1 - SLIP), rel=0.004)
        assert lines[name]["confidence"] >= 0.5
    # compact: a summary, not a spectrum (the arrays stay in the figure)
    assert len(json.dumps(env)) < 4000
    # the CSV lists every defect line looked for: 4 defects x 3 harmonics, plus sidebands found
    csv = (out / "tables" / "envelope_lines.csv").read_text().splitlines()
    assert len(csv) - 1 >= 12


def test_the_channel_section_shows_the_envelope_figure_whose_legend_agrees(faulty_report):
    rep, out = faulty_report
    (env,) = rep.envelopes
    assert (out / "figures" / "envelope_gen_acceleration_y.png").is_file()
    page = (out / "report.html").read_text()
    section = page[page.index('<details id="ch-gen_acceleration_y">'):]
    section = section[:section.index("</details>")]
    assert 'id="fig-envelope_gen_acceleration_y"' in section
    assert "bearing path: gen_de.bpfo" in section
    md = (out / "report.md").read_text()
    md = md[md.index("## Bearing path (envelope)"):]
    assert env.summary().startswith("band 2000-4000 Hz (kurtogram), found gen_de.bpfo 1x, 2x")
    assert "bpfo 1x, 2x" in md.splitlines()[2]
    assert f'<figcaption>Envelope spectrum of gen/acceleration/y: {env.summary()}' in section
    from cmtools.report._figures import envelope_figure

    fig = envelope_figure(env)
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    found = [t for t in texts if t.startswith("found ")]
    assert len(found) == 1 and found[0].startswith("found gen_de.bpfo: 1x, 2x")
    assert f"slip {100 * env.families['slip'].iloc[0]:.2g} %" in found[0]
    assert any(t.startswith(f"gen_de.bpfo {BPFO_HZ:.4g} Hz") for t in texts)
    assert ax.get_xlabel() == "frequency [Hz]" and "m/s^2" in ax.get_ylabel()
    # the markers sit on the peaks found (x) and the dashed lines on the nominal 1x lines
    marks = [ln for ln in ax.get_lines() if ln.get_marker() == "v"]
    np.testing.assert_allclose(marks[0].get_xdata(), env.found["frequency_hz"])


def test_healthy_control_claims_no_bearing_line(drivetrain):
    rep = build_report(_record(False, seed=5), drivetrain, campbell=None)
    env = rep.spectra[0].to_dict()["envelope"]
    assert env["n_lines_found"] == 0
    assert all(not b["families"] for b in env["bearings"])
    assert rep.envelopes[0].lines["found"].sum() == 0


def test_identify_returns_the_envelope_path_beside_the_fft(drivetrain):
    """``bearing_envelope=True`` gives the very result of ``method="envelope"`` (one bearing
    path, not a second envelope spectrum)."""
    rec = _record(True)
    beside = identify(rec, drivetrain, bearing_envelope=True).envelope
    alone = identify(rec, drivetrain, method="envelope").envelope
    assert beside.to_dict() == alone.to_dict()
    np.testing.assert_array_equal(beside.amplitude, alone.amplitude)
    assert alone.to_frame().columns[0] == "bearing"
    # a drivetrain without bearings has nothing to look for, unless a band is given
    bare = drivetrain.replace(".toml", "_bare.toml")
    with open(bare, "w") as fh:
        fh.write(TOML[:TOML.index("[[bearings]]")])
    assert identify(rec, bare, bearing_envelope=True).envelope is None
    given = identify(rec, bare, bearing_envelope=True, envelope_band_hz=(2000.0, 4000.0)).envelope
    assert given.band_source == "given" and given.band_hz == (2000.0, 4000.0)
    assert given.lines.empty and given.to_dict()["bearings"] == []


def test_a_bad_envelope_band_is_refused_before_work(drivetrain):
    from cmtools.errors import InputError

    with pytest.raises(InputError, match="envelope_band_hz: must be"):
        build_report(_record(False), drivetrain, envelope_band_hz=(4000.0, 2000.0))


def test_cli_report_envelope_band(drivetrain, tmp_path, capsys, monkeypatch):
    """``cmtools report --envelope-band LO:HI --prewhiten`` reaches the report's settings; a
    reversed band is one line on stderr and exit status 2, before any work."""
    import cmtools.report as report_pkg
    from cmtools.cli import main

    path = tmp_path / "rec.h5"
    _record(False).save(path)
    rc = main(["report", str(path), "-d", drivetrain, "--envelope-band", "4000:2000",
               "-o", str(tmp_path / "bad")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "--envelope-band HI" in err
    assert not (tmp_path / "bad").exists()
    seen = {}

    def fake(*args, **kwargs):
        seen.update(kwargs)
        raise SystemExit(0)

    monkeypatch.setattr(report_pkg, "build_report", fake)
    with pytest.raises(SystemExit):
        main(["report", str(path), "-d", drivetrain, "--envelope-band", "2000:4000",
              "--prewhiten", "-o", str(tmp_path / "ok")])
    assert seen["envelope_band_hz"] == (2000.0, 4000.0) and seen["prewhiten"] is True


def test_one_verdict_cmtools_identify_envelope_gives_the_report_entry(faulty_report, tmp_path,
                                                                      capsys, drivetrain):
    """``cmtools identify --method envelope`` at the speed the report used prints the same
    envelope entry the report carries, and names the family in its table."""
    from cmtools.cli import main

    rep, out = faulty_report
    data = json.loads((out / "report.json").read_text())
    ch = "gen/acceleration/y"
    speed = data["provenance"]["identification_details"][ch]["speed_rpm_used"]
    path = tmp_path / "rec.h5"
    _record(True).save(path)
    args = ["identify", str(path), "-d", drivetrain, "--method", "envelope", "--speed",
            repr(speed), "--max-peaks", "200"]
    assert main(args + ["--format", "json"]) == 0
    cli = json.loads(capsys.readouterr().out)["envelope"]
    assert cli == data["spectra"][0]["envelope"]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "# bearing path: band 2000-4000 Hz (kurtogram), found gen_de.bpfo 1x, 2x" in table


@pytest.mark.parametrize("record,fs_hz,family", [("12k_Drive_End_OR007at6_0_130.mat", 12_000.0,
                                                  "de.bpfo"),
                                                 ("normal_0_97.mat", 48_000.0, None)])
def test_real_cwru_records_in_the_report(shared_dir, record, fs_hz, family):
    """On the CWRU rig's own records (its preset's documented geometry), the report's
    envelope entry names the drive-end outer-race fault with its 2x within 1 % of the
    nominal BPFO (measured 0.32 % above it, 2x and 3x too: the rig's recorded speed is a
    little low; slip -0.32 %), and
    nothing on the healthy record."""
    from cmtools.records import read_record

    rec = read_record(shared_dir / "datasets" / "real" / "cwru_bearing" / record, fs_hz=fs_hz)
    rep = build_report(rec, "cwru-rig", channels=["de/acceleration"], campbell=None)
    env = rep.spectra[0].to_dict()["envelope"]
    fams = {f["family"]: f for b in env["bearings"] for f in b["families"]}
    if family is None:
        assert fams == {} and env["n_lines_found"] == 0
        return
    assert set(fams) == {family}
    lines = {ln["match"]: ln for ln in fams[family]["lines"]}
    assert {family, f"{family}.2x"} <= set(lines)
    nominal = {b["bearing"]: b for b in env["bearings"]}["de"]["defect_frequencies_hz"]["bpfo"]
    for k, name in ((1, family), (2, f"{family}.2x")):
        assert lines[name]["frequency_hz"] == pytest.approx(k * nominal, rel=0.01)


def test_the_bearing_path_can_be_left_out(drivetrain):
    rep = build_report(_record(True), drivetrain, campbell=None, bearing_envelope=False)
    assert rep.envelopes == [] and rep.spectra[0].to_dict()["envelope"] is None
