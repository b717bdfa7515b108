"""``cmtools report --baseline``: one record's indicators against its turbine's fleet baseline
(thresholds of :func:`cmtools.indicators.fleet.fleet_alarms`, as a batch's alarms.json)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from cmtools.indicators import record_indicators
from cmtools.indicators.fleet import baseline_comparison, fleet_alarms, indicator_columns

DT = "zhang2017-2mw"
CHANNEL = "gearbox/acceleration/y"
FM4 = f"ind:fm4@shaft3@{CHANNEL}"


def _record(tmp_path):
    from cmtools.records import Channel, Record

    rng = np.random.default_rng(4)
    fs = 5000.0
    t = np.arange(int(6 * fs)) / fs
    x = np.sin(2 * np.pi * 21 * (1790 / 60) * t) + 0.5 * rng.normal(size=len(t))
    path = tmp_path / "T7" / "r.h5"
    path.parent.mkdir()
    rec = Record([Channel(CHANNEL, x, "acceleration", "m/s^2")], fs, metadata={"speed_rpm": 1790.0})
    rec.save(path)
    return rec, path


def _alarms_json(tmp_path, cols):
    """A turbine 'T7' whose 8 baseline records scatter by +-5 % around the record's values,
    except FM4 whose baseline sits at half the record's: the record is above that threshold."""
    rows = []
    for k in range(8):
        vals = {c: v * (1 + 0.05 * np.sin(1.7 * k + j)) * (0.5 if c == FM4 else 1.0)
                for j, (c, v) in enumerate(cols.items()) if c.startswith("ind:") and np.isfinite(v)}
        rows.append({"turbine": "T7", "record": f"b{k}", "start_time": f"2026-01-0{k + 1}T00:00:00Z",
                     "speed_rpm": 1790.0, **vals})
    res = fleet_alarms(pd.DataFrame(rows), n_baseline=8, min_baseline=5)
    from cmtools._json import clean

    doc = {"schema": "cmtools-fleet-alarms", "schema_version": "1.0",      # as batch writes it
           "thresholds": [clean(r) for r in res.thresholds.to_dict(orient="records")]}
    p = tmp_path / "alarms.json"
    p.write_text(json.dumps(doc))
    return p, res


def test_report_lists_the_records_indicators_against_its_turbines_baseline(tmp_path):
    from cmtools.cli import main
    from cmtools.report import validate_report_json

    rec, path = _record(tmp_path)
    cols = indicator_columns(record_indicators(rec, DT, channel=CHANNEL))
    alarms, res = _alarms_json(tmp_path, cols)
    out = tmp_path / "rep"
    assert main(["report", str(path), "-d", DT, "--baseline", str(alarms), "--no-figures",
                 "--quiet", "--jobs", "1", "-o", str(out)]) == 0
    data = json.loads((out / "report.json").read_text())
    assert validate_report_json(data)
    b = data["baseline"]
    assert b["turbine"] == "T7"                      # from the record's folder, as batch does
    th = res.thresholds.set_index("indicator")
    assert {r["indicator"] for r in b["rows"]} == set(th.index)
    for r in b["rows"]:
        assert r["value"] == pytest.approx(cols[r["indicator"]], rel=1e-9)
        assert r["threshold"] == pytest.approx(th.at[r["indicator"], "threshold"], rel=1e-12)
        assert r["above"] == (r["value"] > r["threshold"])
    above = [r["indicator"] for r in b["rows"] if r["above"]]
    assert above == [FM4]                            # the only baseline set at half the value
    html = (out / "report.html").read_text()
    assert 'id="baseline"' in html and "fm4@shaft3" in html


def test_baseline_comparison_picks_the_bin_of_the_speed():
    th = pd.DataFrame([
        {"turbine": "A", "bin": 0, "indicator": "ind:x@s@c", "baseline_n": 5, "log_mean": 0.0,
         "log_std": 0.1, "log_shift": 0.0, "threshold": 1.5, "speed_min_rpm": 1000.0,
         "speed_max_rpm": 1400.0},
        {"turbine": "A", "bin": 1, "indicator": "ind:x@s@c", "baseline_n": 6, "log_mean": np.log(2.0),
         "log_std": 0.1, "log_shift": 0.0, "threshold": 2.5, "speed_min_rpm": 1500.0,
         "speed_max_rpm": 1800.0}])
    r = baseline_comparison({"ind:x@s@c": 2.0}, th, "A", speed_rpm=1600.0)
    assert len(r) == 1 and r[0]["bin"] == 1 and r[0]["baseline"] == pytest.approx(2.0)
    assert r[0]["ratio"] == pytest.approx(0.8) and not r[0]["above"]
    r = baseline_comparison({"ind:x@s@c": 2.0}, th, "A", speed_rpm=1420.0)   # nearest: bin 0
    assert r[0]["bin"] == 0 and r[0]["above"]
    assert baseline_comparison({"ind:x@s@c": 2.0}, th, "B") == []


def test_bad_baseline_file_exits_2_before_any_work(tmp_path, capsys):
    from cmtools.cli import main

    rec, path = _record(tmp_path)
    bad = tmp_path / "nope.json"
    bad.write_text('{"schema": "something-else"}')
    assert main(["report", str(path), "-d", DT, "--baseline", str(bad), "-o",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "baseline: must be a cmtools-fleet-alarms file" in err
    assert not (tmp_path / "o" / "report.json").exists()
