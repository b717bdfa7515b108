"""Fleet alarms: the prediction-bound rule by hand, bin merging, zone worsening, and the
batch's alarm files (on a summary frame; the batch machinery itself is tested in
test_batch_fleet.py)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from cmtools.errors import InputError
from cmtools.indicators.fleet import fleet_alarms

COL = "ind:fm4@shaft3@gearbox/acceleration/y"


def _frame(values, turbine="T1", speeds=None, zones=None):
    n = len(values)
    f = pd.DataFrame({"turbine": turbine, "record": [f"{turbine}-{k:02d}" for k in range(n)],
                      "start_time": [f"2026-01-{k + 1:02d}T00:00:00Z" for k in range(n)],
                      "speed_rpm": speeds if speeds is not None else np.full(n, 1500.0),
                      COL: values})
    if zones is not None:
        f["zone:acceleration_rms[10-2000]@gearbox@g/acceleration"] = zones
        f["ind:acceleration_rms[10-2000]@gearbox@g/acceleration"] = 1.0
    return f


def test_threshold_is_the_log_normal_prediction_bound_by_hand():
    base = np.array([3.0, 3.1, 2.9, 3.2, 2.95, 3.05, 3.15, 2.85])
    later = np.array([3.1, 4.0, 6.0])
    res = fleet_alarms(_frame(np.r_[base, later]), n_baseline=8, min_baseline=5,
                       false_alert_rate=0.01)
    c = np.median(base)
    y = np.log(base + c)
    bound = y.mean() + scipy.stats.t.ppf(1 - 0.01, 7) * y.std(ddof=1) * np.sqrt(1 + 1 / 8)
    thr = float(res.thresholds["threshold"].iloc[0])
    assert thr == pytest.approx(np.exp(bound) - c, rel=1e-12)   # one monitored indicator: K = 1
    expect = [f"T1-{8 + k:02d}" for k, v in enumerate(later) if v > thr]
    assert list(res.alarms["record"]) == expect and expect == ["T1-09", "T1-10"]
    assert res.first_alert("T1") == 9


def test_bins_merge_until_each_has_enough_baseline_records():
    rng = np.random.default_rng(0)
    speeds = np.r_[np.full(5, 1200.0), np.full(3, 1800.0), np.full(6, 1800.0)]
    values = 3 + 0.1 * rng.normal(size=14)
    res = fleet_alarms(_frame(values, speeds=speeds), n_baseline=8, min_baseline=5,
                       n_speed_bins=2, n_load_bins=1)
    # the 1800 rpm bin has 3 baseline records (< 5): merged into the 1200 rpm bin
    assert res.frame["bin"].nunique() == 1
    assert list(res.thresholds["baseline_n"]) == [8]
    res2 = fleet_alarms(_frame(values, speeds=speeds), n_baseline=8, min_baseline=3,
                        n_speed_bins=2, n_load_bins=1)
    assert res2.frame["bin"].nunique() == 2
    assert sorted(res2.thresholds["baseline_n"]) == [3, 5]


def test_zone_worsening_alerts_once_per_step():
    zones = ["A/B", "A/B", "C", "C", "D", "C", "D"]
    res = fleet_alarms(_frame(np.full(7, 3.0) + np.arange(7) * 1e-3, zones=zones), n_baseline=5,
                       min_baseline=3)
    z = res.alarms[res.alarms["kind"] == "zone"]
    assert list(z["record"]) == ["T1-02", "T1-04", "T1-06"] and list(z["zone"]) == ["C", "D", "D"]


def test_bad_settings():
    with pytest.raises(InputError, match="min_baseline"):
        fleet_alarms(_frame(np.ones(5)), min_baseline=2)
    with pytest.raises(InputError, match="turbine"):
        fleet_alarms(pd.DataFrame({"record": [1]}))


def test_batch_alarm_files(tmp_path):
    from cmtools.batch._alarms import write_alarms

    steady = 3 + 0.1 * np.sin(np.arange(12))          # later records inside the baseline's range
    frames = [_frame(steady.copy(), turbine=t) for t in ("A", "B")]
    frames[1].loc[11, COL] = 30.0
    frame = pd.concat(frames, ignore_index=True)
    frame["status"] = "ok"
    paths = write_alarms(frame, tmp_path)
    al = pd.read_csv(paths["alarms_csv"])
    assert list(al["record"]) == ["B-11"]
    doc = json.loads(paths["alarms_json"].read_text())
    assert doc["alarms"][0]["record"] == "B-11" and "rule" in doc["settings"]
    assert paths["indicator_trends"][0].read_bytes()[:4] == b"\x89PNG"


def test_na4_columns_follow_each_turbines_history():
    from cmtools.indicators import ensemble_from_moments

    f = _frame(np.full(4, 3.0))
    f["ind:residual.moment4@shaft3@g"] = [3.0, 48.0, 3.0, 12.0]
    f["ind:residual.variance@shaft3@g"] = [1.0, 4.0, 1.0, 2.0]
    res = fleet_alarms(f, n_baseline=3, min_baseline=3)
    np.testing.assert_allclose(res.frame["ind:na4@shaft3@g"],
                               ensemble_from_moments([3.0, 48.0, 3.0, 12.0], [1.0, 4.0, 1.0, 2.0]))
    assert res.frame["ind:na4@shaft3@g"].iloc[0] == pytest.approx(3.0)
