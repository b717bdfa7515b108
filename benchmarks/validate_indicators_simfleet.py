"""Fleet alarms on the cmtools simulator's fleet (slow: ~200 simulated records).

10 turbines x 20 records of srikanth2016 (3 s at 5.12 kHz, CMS housing sensors, field
excitation, varying wind and speed) written by :func:`cmtools.simulation.fleet.simulate_fleet`
in two calls: 8 healthy records per turbine, then 12 in which T02 grows an outer-race defect
on gear3's bearing (severity 0 -> 1) and T03 a gear3 tooth crack (severity 0 -> 0.4, a 20 %
local stiffness loss). Indicators of the HSS bearing sensor (:func:`record_indicators`, the
preset plus the bearing geometry the simulator assumes for gear3: 16 x 30 mm on 200 mm),
alarms by :func:`cmtools.indicators.fleet.fleet_alarms` with its defaults (first 8 records
the baseline). The simulator's fault metadata only scores the alerts.

Run: ``python benchmarks/validate_indicators_simfleet.py``.
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

N_TURBINES, HEALTHY, GROWING = 10, 8, 12
SENSOR = "hss_bearing/acceleration/radial"
BEARING = """
[[bearings]]
name = "gear3 bearing"
key = "hss"
shaft = "shaft3"
rolling_elements = 16
element_diameter_mm = 30.0
pitch_diameter_mm = 200.0
contact_angle_deg = 0
"""


def run() -> list[dict]:
    import pandas as pd

    from cmtools.drivetrain.presets import __file__ as presets_init
    from cmtools.indicators import record_indicators
    from cmtools.indicators.fleet import fleet_alarms, indicator_columns
    from cmtools.records import read_record
    from cmtools.simulation.faults import Fault
    from cmtools.simulation.fleet import simulate_fleet

    tmp = Path(tempfile.mkdtemp(prefix="cmtools-simfleet-"))
    toml = tmp / "srikanth2016-bearing.toml"
    toml.write_text((Path(presets_init).parent / "srikanth2016.toml").read_text() + BEARING)
    common = dict(turbines=N_TURBINES, duration_s=3.0, fs_hz=5120.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = simulate_fleet("srikanth2016", tmp / "healthy", records_per_turbine=HEALTHY, seed=0,
                           start_time="2026-01-01T00:00:00Z", **common)
        b = simulate_fleet("srikanth2016", tmp / "growing", records_per_turbine=GROWING,
                           seed=500, start_time="2026-01-10T00:00:00Z",
                           faults={"T02": [Fault("outer_race", "gear3", severity=1.0)],
                                   "T03": [Fault("tooth_crack", "gear3", severity=0.4)]},
                           **common)
    rows = []
    for r in a.rows + b.rows:
        rec = read_record(r["path"])
        tab = record_indicators(rec, toml, channel=SENSOR)
        sev = max([f["severity"] for f in r["faults"]] or [0.0])
        row = {"turbine": r["turbine_id"], "record": Path(r["path"]).stem + ("h" if r in a.rows else "g"),
               "start_time": rec.start_time, "speed_rpm": tab.speed_rpm, "severity": sev}
        row.update(indicator_columns(tab))
        rows.append(row)
    f = pd.DataFrame(rows)
    res = fleet_alarms(f)
    out = []
    for turb, pattern, label, final in (("T02", r"envelope\.", "bearing (envelope)", 1.0),
                                        ("T03", r"@shaft3@", "crack (shaft3 TSA)", 0.4)):
        first = res.first_alert(turb, pattern)
        g = res.frame[res.frame["turbine"] == turb].reset_index(drop=True)
        sev = None if first is None else float(g["severity"].iloc[first])
        out.append({"check": f"simulated fleet: {label} first alert (record)", "value": first,
                    "severity_at_alert": sev, "final_severity": final,
                    "goal": "before the last record (19)",
                    "holds": first is not None and first < HEALTHY + GROWING - 1})
    healthy = f[~f["turbine"].isin(["T02", "T03"])]
    al = res.alarms
    n_false = al[al["turbine"].isin(healthy["turbine"])]["record"].nunique()
    out.append({"check": "simulated fleet: healthy records alerted", "value": n_false / len(healthy),
                "records": len(healthy), "goal": "<= 0.01", "holds": n_false / len(healthy) <= 0.01})
    by_kind = al.groupby("kind")["record"].nunique().to_dict()
    out.append({"check": "simulated fleet: alerted records by kind", "value": str(by_kind),
                "goal": "reported", "holds": None})
    f.to_pickle(tmp / "frame.pkl")
    return out


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    from run import _print_rows

    _print_rows(run())
