"""Statistical validation of the condition indicators (issue #15), on signals built from their
definitions in ``_indicator_signals.py`` (independent of the cmtools simulator).

1. Gear crack (20 % local stiffness loss of one pinion tooth, 35 revolutions of the monitored
   shaft, speed varying +-1 % within the record and given per sample): ROC AUC of FM4 and M6A
   of the difference signal over 20 healthy and 20 cracked seeds, at three sensor-noise
   levels; control: healthy vs healthy seeds.
2. Planet fault located by the vibration separation, 3, 4 and 5 planets, 8 seeds each.
3. Fleet: 10 turbines x 20 records (speed 1100-1800 rpm, load from a power curve); turbine
   T03 grows a pinion crack (stiffness loss 3 % -> 30 % over records 10-19), T07 an
   outer-race defect; baseline = the first 8 records; alerts by the documented rule of
   :mod:`cmtools.indicators.fleet`. Both faults alerted before their final severity, false
   alerts on at most 1 % of the healthy turbines' records, identical results on a Dask
   distributed scheduler. Writes the trend figure ``docs/indicators_fleet_alarms.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from _indicator_signals import planetary_record, turbine_record  # noqa: E402

SEEDS = 20
N_TURBINES, N_RECORDS, N_BASELINE = 10, 20, 8
CRACK_TURBINE, BEARING_TURBINE = "T03", "T07"


def _auc(neg, pos) -> float:
    """Mann-Whitney estimate of P(pos > neg) (ties count half)."""
    neg, pos = np.asarray(neg), np.asarray(pos)
    gt = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return float(gt / (len(pos) * len(neg)))


def _gear(seed, crack, noise):
    from cmtools.indicators import gear_indicators, time_synchronous_average

    x, rpm, fs = turbine_record(1000 + seed, speed_rpm=1500.0, load=0.7, crack=crack,
                                seconds=1.4, noise=noise)
    tsa = time_synchronous_average(x, fs, speed_rpm=rpm, shaft="generator")
    g = gear_indicators(tsa, {"stage3.mesh": 21})
    return g.value("fm4"), g.value("m6a"), tsa.n_averages


def gear_roc() -> list[dict]:
    rows = []
    for noise in (0.5, 1.0, 2.0):
        h = np.array([_gear(s, 0.0, noise) for s in range(SEEDS)])
        c = np.array([_gear(s + 500, 0.2, noise) for s in range(SEEDS)])
        # SNR: healthy mesh vibration RMS (2 x load = 1.4 m/s^2) over the noise RMS
        snr_db = 20 * np.log10(1.4 / noise)
        for k, name in ((0, "fm4"), (1, "m6a")):
            auc = _auc(h[:, k], c[:, k])
            rows.append({"check": f"crack 20 %: AUC {name}", "noise_rms": noise,
                         "snr_db": round(snr_db, 1), "revolutions": int(h[0, 2]), "value": auc,
                         "goal": ">= 0.95 (at the 3 dB SNR of the headline)" if noise == 1.0 else "reported",
                         "holds": bool(auc >= 0.95) if noise == 1.0 else None})
    h2 = np.array([_gear(s + 200, 0.0, 1.0) for s in range(SEEDS)])
    h = np.array([_gear(s, 0.0, 1.0) for s in range(SEEDS)])
    auc0 = _auc(h[:, 0], h2[:, 0])
    rows.append({"check": "control healthy vs healthy: AUC fm4", "noise_rms": 1.0, "value": auc0,
                 "goal": "0.5 +- 0.2 (no separation)", "holds": bool(abs(auc0 - 0.5) <= 0.2)})
    return rows


def planets() -> list[dict]:
    from cmtools.indicators import vibration_separation

    rows = []
    for p in (3, 4, 5):
        hits = 0
        n = 8
        for s in range(n):
            faulty = s % p
            x, fs, fc = planetary_record(300 + 10 * p + s, faulty, planets=p, ring=96,
                                         planet=37 if p != 4 else 38)
            sep = vibration_separation(x, fs, ring_teeth=96, planet_teeth=37 if p != 4 else 38,
                                       planets=p, speed_rpm=60 * fc)
            hits += sep.located_planet() == faulty + 1
        rows.append({"check": f"planet fault located, {p} planets", "value": hits / n,
                     "goal": "1.0 (every seed)", "holds": hits == n})
    return rows


# -- fleet -----------------------------------------------------------------------------------

def _plan():
    """``[(turbine, k, seed, speed_rpm, load, crack, bearing, start_time)]``."""
    rng = np.random.default_rng(42)
    plan = []
    for i in range(N_TURBINES):
        turb = f"T{i + 1:02d}"
        for k in range(N_RECORDS):
            speed = float(rng.uniform(1100, 1800))
            load = float(np.clip((speed - 1050) / 750, 0.15, 1.0) * rng.uniform(0.85, 1.1))
            grow = max(0, k - 9) / 10          # 0 .. 1 over records 10 .. 19
            crack = 0.3 * grow if turb == CRACK_TURBINE else 0.0
            bearing = 6.0 * grow if turb == BEARING_TURBINE else 0.0
            day = f"2026-{1 + k // 10:02d}-{1 + 2 * (k % 10):02d}T{i:02d}:00:00Z"
            plan.append((turb, k, 10_000 * i + k, speed, load, crack, bearing, day))
    return plan


def fleet_task(item) -> dict:
    """One record: build it, compute its indicators, return the flat row (module level, so
    a Dask worker can run it)."""
    from cmtools.indicators import record_indicators
    from cmtools.indicators.fleet import indicator_columns
    from cmtools.records import Channel, Record

    turb, k, seed, speed, load, crack, bearing, start = item
    x, rpm, fs = turbine_record(seed, speed_rpm=speed, load=load, crack=crack, bearing=bearing)
    rec = Record([Channel("gearbox/acceleration/y", x, "acceleration", "m/s^2"),
                  Channel("generator/speed", rpm, "speed", "rpm")], fs, start_time=start,
                 metadata={"turbine": turb, "power_w": 2.0e6 * load})
    tab = record_indicators(rec, "zhang2017-2mw")
    row = {"turbine": turb, "record": f"{turb}-{k:02d}", "start_time": rec.start_time,
           "speed_rpm": tab.speed_rpm, "power_w": 2.0e6 * load, "crack": crack,
           "bearing": bearing}
    row.update(indicator_columns(tab))
    return row


def _frame(rows):
    import pandas as pd

    return pd.DataFrame(rows)


def fleet() -> list[dict]:
    import pandas as pd

    from cmtools.indicators.fleet import fleet_alarms

    plan = _plan()
    local = _frame([fleet_task(p) for p in plan])
    res = fleet_alarms(local, n_baseline=N_BASELINE)
    rows = []
    for turb, pattern, label in ((CRACK_TURBINE, r"^ind:(?:fm4|m6a)@shaft3@", "crack (FM4/M6A shaft3)"),
                                 (BEARING_TURBINE, r"^ind:envelope\.bpfo@hss_de@", "bearing (envelope.bpfo)")):
        first = res.first_alert(turb, pattern)
        f = local[local["turbine"] == turb].reset_index(drop=True)
        sev = f["crack" if "crack" in label else "bearing"]
        at = None if first is None else float(sev.iloc[first])
        rows.append({"check": f"{label} first alert: record", "value": first,
                     "severity_at_alert": at, "final_severity": float(sev.iloc[-1]),
                     "goal": f"before the last record ({N_RECORDS - 1})",
                     "holds": first is not None and first < N_RECORDS - 1})
    healthy = local[~local["turbine"].isin([CRACK_TURBINE, BEARING_TURBINE])]
    al = res.alarms
    false = al[al["turbine"].isin(healthy["turbine"])]
    n_false = false["record"].nunique()
    rate = n_false / len(healthy)
    rows.append({"check": "false alerts, healthy turbines", "value": rate,
                 "records_alerted": int(n_false), "records": len(healthy),
                 "indicators_monitored": len(res.monitored),
                 "goal": "<= 0.01 of the healthy records", "holds": rate <= 0.01})
    wrong = al[(al["turbine"] == CRACK_TURBINE) & al["indicator"].str.contains("envelope")]
    rows.append({"check": "control: crack turbine alerts on bearing indicators", "value": len(wrong),
                 "goal": "0", "holds": len(wrong) == 0})
    # Dask distributed scheduler: identical frame and alarms
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        rows.append({"check": "dask identical", "value": None, "goal": "identical", "holds": None})
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            futures = client.map(fleet_task, plan, pure=False)
            dask_rows = client.gather(futures)
        dframe = _frame(dask_rows)
        same = local.equals(dframe)
        dres = fleet_alarms(dframe, n_baseline=N_BASELINE)
        same_alarms = res.alarms.equals(dres.alarms)
        rows.append({"check": "dask distributed scheduler: identical indicators and alarms",
                     "value": bool(same and same_alarms), "goal": "identical (exact)",
                     "holds": bool(same and same_alarms)})
    _figure(res)
    return rows


def _figure(res):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cmtools._atomic import atomic_path

    fig = Figure(figsize=(10, 7.5), dpi=100)
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 1)
    res.plot("ind:fm4@shaft3@gearbox/acceleration/y", ax=axs[0])
    res.plot("ind:envelope.bpfo@hss_de@gearbox/acceleration/y", ax=axs[1])
    axs[0].set_title(f"FM4 of the generator shaft (TSA): {CRACK_TURBINE} grows a pinion crack "
                     "from record 10", fontsize=9, loc="left")
    axs[1].set_title(f"squared-envelope BPFO of hss_de: {BEARING_TURBINE} grows an outer-race "
                     "defect from record 10", fontsize=9, loc="left")
    for ax in axs:
        ax.tick_params(axis="x", labelrotation=15, labelsize=7)
    fig.tight_layout()
    target = HERE.parent / "docs" / "indicators_fleet_alarms.png"
    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=100, format="png", metadata={"Software": None})


def run() -> list[dict]:
    return gear_roc() + planets() + fleet()


if __name__ == "__main__":
    from run import _print_rows

    _print_rows(run())
