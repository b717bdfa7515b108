"""Report: content against a known ground truth, schema, files written atomically, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cmtools.batch._synthetic import TONES, synthetic_record
from cmtools.errors import InputError
from cmtools.kinematics import frequency_table
from cmtools.drivetrain import load_drivetrain
from cmtools.records import Channel, Record
from cmtools.report import build_report, load_schema, write_report

# module-scoped fixtures are built once: the module runs on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("report_build")

jsonschema = pytest.importorskip("jsonschema")

SPEED = 18.0


@pytest.fixture(scope="module")
def record():
    return synthetic_record(SPEED, duration_s=8.0, fs_hz=2048.0, noise=0.02, seed=3)


@pytest.fixture(scope="module")
def report(record):
    return build_report(record, "srikanth2016")


@pytest.fixture(scope="module")
def written(report, tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    write_report(report, out)
    return out


def test_every_ground_truth_line_found_with_small_error(report, record):
    gt = report.ground_truth
    assert len(gt) == len(TONES)
    assert gt["below_nyquist"].all() and gt["found"].all()
    # frequency error: a small fraction of the 0.125 Hz resolution (kernel-fit interpolation)
    assert np.abs(gt["error_hz"].to_numpy(float)).max() < 0.02
    # amplitude: the Hann window with its coherent gain divided out reads tones within 1 %
    truth = record.ground_truth.set_index("name")["amplitude"]
    amp = gt.set_index("name")["amplitude"]
    np.testing.assert_allclose(amp[truth.index], truth, rtol=0.01)
    mesh = gt[gt["kind"] == "mesh"]
    assert len(mesh) == 4 and mesh["found"].all()


def test_no_confident_peak_left_unexplained(report):
    strong = report.identified[report.identified["confidence"] >= report.confidence_threshold]
    assert len(strong) >= len(TONES)
    explained = (strong["category"] == "matched") | strong["ground_truth_name"].notna()
    assert explained.all(), strong[~explained]
    assert report.summary()["n_unexplained"] == 0


def test_matched_names_are_the_lines_put_in(report):
    acc = report.matched[report.matched["channel"] == "gearbox/acceleration/y"]
    assert set(acc["match"]) == {name for name, _ in TONES}
    tq = report.matched[report.matched["channel"] == "stage2.mesh/internal_torque"]
    assert list(tq["match"]) == ["stage2.mesh.1x"]
    np.testing.assert_allclose(tq["amplitude"], 2000.0, rtol=0.01)
    assert [s.internal for s in report.spectra] == [False, True]


def _free_frequency(table, lo, hi, clearance_hz):
    f = np.sort(table["frequency_hz"].to_numpy())
    for cand in np.arange(lo, hi, 0.37):
        if np.min(np.abs(f - cand)) > clearance_hz:
            return float(cand)
    raise AssertionError("no free frequency")


def test_foreign_tone_is_unexplained_and_natural_frequency_is_a_candidate(record):
    dt = load_drivetrain("srikanth2016")
    table = frequency_table(dt, SPEED)
    f_bad = _free_frequency(table, 130.0, 160.0, 2.0)
    f_nat = _free_frequency(table, 400.0, 450.0, 2.0)
    t = record.time_s()
    x = record["gearbox/acceleration/y"] + 0.3 * np.sin(2 * np.pi * f_bad * t) \
        + 0.3 * np.sin(2 * np.pi * f_nat * t)
    rec = Record([Channel("gearbox/acceleration/y", x, "acceleration")], record.fs_hz,
                 metadata={"speed_rpm": SPEED})
    rep = build_report(rec, dt, natural_frequencies_hz=[f_nat * 1.01], campbell=None)
    un = rep.unexplained
    assert len(un) == 1 and abs(un["frequency_hz"].iloc[0] - f_bad) < 0.02
    nc = rep.natural_candidates
    assert len(nc) == 1 and abs(nc["frequency_hz"].iloc[0] - f_nat) < 0.02
    assert rep.ground_truth is None


def test_report_json_validates_and_matches_the_report(report, written):
    data = json.loads((written / "report.json").read_text())
    jsonschema.Draft202012Validator.check_schema(load_schema())
    jsonschema.validate(data, load_schema(), cls=jsonschema.Draft202012Validator)
    assert data["summary"]["n_matched"] == len(report.matched)
    assert data["summary"]["ground_truth"]["found"] == len(TONES)
    assert {f["file"] for f in data["figures"]} == {
        "figures/" + p.name for p in (written / "figures").glob("*.png")}
    # 2 spectra, band-energy map, band spectra, the bearing envelope (the preset has
    # rolling bearings), Campbell
    assert len(data["figures"]) == 6
    assert sum(f["section"] == "envelope" for f in data["figures"]) == 1
    # a broken document is rejected
    bad = dict(data, speed_rpm=-1.0)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, load_schema(), cls=jsonschema.Draft202012Validator)


def test_html_is_self_contained_and_markdown_links_figures(written):
    html = (written / "report.html").read_text()
    assert html.count('src="data:image/png;base64,') == 6
    for needle in ("http://", "https://", "<script", "<link"):
        assert needle not in html
    md = (written / "report.md").read_text()
    for p in (written / "figures").glob("*.png"):
        assert f"(figures/{p.name})" in md
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_campbell_section_from_another_drivetrain(record, reference):
    nat = reference("seed002_zhang2017")["table_7_natural_frequencies"]["frequencies"]
    rep = build_report(record, "srikanth2016",
                       campbell={"drivetrain": "zhang2017-2mw", "natural_frequencies_hz": nat})
    c = rep.campbell
    assert c.natural_frequencies_hz == pytest.approx(nat)
    assert c.operating_range_rpm == (1050.0, 1900.0)
    # every crossing speed is f_n / slope exactly
    cr = c.crossings
    np.testing.assert_allclose(cr["crossing_speed_rpm"] * cr["slope_hz_per_rpm"],
                               cr["natural_frequency_hz"], rtol=1e-12)
    assert len(c.to_check) == int(cr["in_margin_range"].sum())


def test_write_keeps_other_files_and_fails_cleanly(report, tmp_path, monkeypatch):
    from cmtools.outputs import verify_output_set

    folder = tmp_path / "demo"
    folder.mkdir()
    (folder / "record.h5").write_bytes(b"keep me")
    (folder / "figures").mkdir()
    (folder / "figures" / "mine.png").write_bytes(b"the user's figure")
    write_report(report, folder)
    drawn = sorted(p.name for p in (folder / "figures").iterdir())
    assert "mine.png" in drawn and len(drawn) > 1
    # overwrite in place without figures: the report's own figures go, the user's stay
    write_report(report, folder, figures=False)
    assert (folder / "record.h5").read_bytes() == b"keep me"
    assert sorted(p.name for p in folder.iterdir()) == [
        "figures", "manifest.json", "record.h5", "report.html", "report.json", "report.md",
        "tables"]
    assert [p.name for p in (folder / "figures").iterdir()] == ["mine.png"]
    assert verify_output_set(folder) == (True, [])

    import cmtools.report._render as render

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(render, "render_html", boom)
    fresh = tmp_path / "fresh"
    with pytest.raises(RuntimeError):
        write_report(report, fresh, figures=False)  # after tables and report.md are staged
    assert not fresh.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_bad_input_is_one_line(record):
    with pytest.raises(InputError, match="^speed_rpm: must be a finite number > 0"):
        build_report(record, "srikanth2016", speed_rpm=-3)
    with pytest.raises(InputError, match="^channel: must be one of"):
        build_report(record, "srikanth2016", channels=["nope/acceleration"])
    with pytest.raises(InputError, match="^settings: must be among"):
        build_report(record, "srikanth2016", colour="red")
    bare = Record([Channel("gearbox/acceleration/y", record["gearbox/acceleration/y"])],
                  record.fs_hz)
    with pytest.raises(InputError, match="^speed_rpm: must be given"):
        build_report(bare, "srikanth2016")


def test_speed_from_a_speed_channel(record):
    n = record.n_samples
    rec = Record([record.channel("gearbox/acceleration/y"),
                  Channel("rotor/speed", np.full(n, SPEED) + 0.01 * np.sin(np.arange(n)))],
                 record.fs_hz)
    rep = build_report(rec, "srikanth2016", campbell=None)
    assert rep.speed_rpm == pytest.approx(SPEED, abs=1e-3)
    assert "rotor/speed" in rep.speed_source
    assert rep.summary()["n_matched"] == len(TONES)


def test_cli_report(record, tmp_path, capsys):
    from cmtools.cli import main

    path = tmp_path / "rec.h5"
    record.save(path)
    nat = tmp_path / "nat.txt"
    nat.write_text("# Hz\n1.64\n2.08\n20.1\n")
    rc = main(["report", str(path), "--drivetrain", "srikanth2016", "--natural-frequencies",
               str(nat), "-o", str(tmp_path / "out")])
    assert rc == 0
    data = json.loads((tmp_path / "out" / "report.json").read_text())
    assert data["campbell"]["natural_frequencies_hz"] == [1.64, 2.08, 20.1]
    import hashlib

    assert data["record"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert "report.html" in capsys.readouterr().out
    rc = main(["report", str(tmp_path / "missing.h5"), "--drivetrain", "srikanth2016",
               "-o", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "must be an existing file" in err


def test_cli_report_on_a_csv_with_given_sample_rate(record, tmp_path, capsys):
    from cmtools.cli import main

    x = record["gearbox/acceleration/y"]
    csv = tmp_path / "rec.csv"
    csv.write_text("gearbox/acceleration/y\n" + "\n".join(f"{v:.9g}" for v in x) + "\n")
    out = tmp_path / "out"
    assert main(["report", str(csv), "--drivetrain", "srikanth2016", "--speed", "18",
                 "--fs", "2048", "-o", str(out)]) == 0
    data = json.loads((out / "report.json").read_text())
    assert data["record"]["fs_hz"] == 2048.0
    assert {m["line"] for m in data["summary"]["matched_lines"]} == {n for n, _ in TONES}


#: the keys a peak row of ``cmtools identify --format json`` and of report.json share
SHARED_PEAK_KEYS = ("frequency_hz", "amplitude", "match", "kind", "harmonic",
                    "line_frequency_hz", "error_hz", "tolerance_hz", "confidence", "explained")


def test_identify_and_report_json_share_peak_keys_and_values(record, report):
    """One spelling per concept: an explained peak carries the same keys with the same values
    in identify's JSON (``Identification.to_dict``, what ``cmtools identify --format json``
    prints) and in report.json; an unexplained one is unexplained in both, and the report's
    ``match_confidence`` is identify's ``confidence``."""
    from cmtools.analysis.identify import identify
    from cmtools.report._build import _search_band

    ch = "gearbox/acceleration/y"
    res = identify(record, "srikanth2016", channel=ch, max_peaks=200,
                   band_hz=_search_band(record.n_samples, record.fs_hz))
    ident = json.loads(json.dumps(res.to_dict(), allow_nan=False))["peaks"]
    rep = json.loads(json.dumps(report.to_dict(), allow_nan=False))["identified"]
    rep = {r["frequency_hz"]: r for r in rep if r["channel"] == ch and r["source"] == "peak"}
    assert len(rep) == len(ident) >= len(TONES)
    n_explained = 0
    for p in ident:
        r = rep[p["frequency_hz"]]                    # the same peak: the same frequency
        assert r["explained"] is p["explained"]
        assert r["match_confidence"] == p["confidence"]
        if p["explained"]:
            n_explained += 1
            assert {k: r[k] for k in SHARED_PEAK_KEYS} == {k: p[k] for k in SHARED_PEAK_KEYS}
        else:
            assert r["match"] is None and r["category"] != "matched"
    assert n_explained == len(report.matched[report.matched["channel"] == ch]) >= len(TONES)
    # the 1.x names are gone everywhere in the document
    text = json.dumps(report.to_dict())
    assert not any(old in text for old in ("match_name", "match_kind", "match_harmonic",
                                           "match_frequency_hz"))


def test_short_record_has_a_note_instead_of_natural_frequencies(written):
    # an 8 s record: no natural frequencies identified from it, and the note says why
    data = json.loads((written / "report.json").read_text())
    nf = data["natural_frequencies_from_record"]
    assert nf["computed"] is False and nf["modes"] == []
    assert "8 s" in nf["note"] and "120 s" in nf["rule"]
