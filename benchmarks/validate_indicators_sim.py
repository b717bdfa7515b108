"""Seeded tooth crack in the cmtools simulator, scored by the indicators (slow: ~1 min of
simulation per record on a loaded 2-core machine).

srikanth2016 under stochastic wind (speed from the record's rotor/speed channel, varying),
field excitation and CMS housing sensors with their noise; ``tooth_crack`` on gear3 (the
32-tooth HSS pinion on shaft3) at severity 0.4, i.e. a 20 % local mesh-stiffness loss
(severity 1 = 0.5, :mod:`cmtools.simulation.faults`); 3 s records = 30.6 revolutions of
shaft3. FM4 and M6A of the shaft3 TSA of the HSS bearing sensor, healthy seeds vs cracked
seeds (different seeds: different wind). The simulator's ground truth only labels which
record has the crack. Goal (issue #15): ROC AUC >= 0.95 (there over 20 seeds; here
``SEEDS`` per class, for time).

Run: ``python benchmarks/validate_indicators_sim.py [SEEDS]``.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

SEEDS = 6
#: FM4 and M6A (the issue's detectors) and the residual's energy (controls what kind of
#: change the crack makes)
INDICATORS = ("fm4", "m6a", "energy_ratio", "residual.rms")
SENSOR = "hss_bearing/acceleration/radial"


def _auc(neg, pos) -> float:
    neg, pos = np.asarray(neg), np.asarray(pos)
    gt = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return float(gt / (len(pos) * len(neg)))


def one(seed: int, severity: float) -> dict:
    from cmtools.indicators import record_indicators
    from cmtools.simulation import Excitation, simulate

    faults = [f"tooth_crack:gear3:severity={severity}"] if severity else []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = simulate("srikanth2016", 3.0, 5120.0, seed, excitation=Excitation.field(),
                       sensors="cms", faults=faults)
    tab = record_indicators(rec, "srikanth2016", channel=SENSOR, shaft="shaft3")
    return {"seed": seed, "severity": severity,
            **{k: tab.value(k, "shaft3") for k in INDICATORS},
            "n_averages": next(r["n_averages"] for r in tab.rows if r["indicator"] == "fm4")}


def run(seeds: int = SEEDS, log: Path | None = None) -> list[dict]:
    res = []
    for s in range(seeds):
        for sev in (0.0, 0.4):
            res.append(one(100 + s + (500 if sev else 0), sev))
            if log is not None:
                log.write_text(json.dumps(res, indent=1))
    h = [r for r in res if r["severity"] == 0]
    c = [r for r in res if r["severity"] > 0]
    rows = []
    for name in INDICATORS:
        auc = _auc([r[name] for r in h], [r[name] for r in c])
        rows.append({"check": f"simulated crack 20 % (gear3): AUC {name}", "seeds_per_class": seeds,
                     "revolutions": h[0]["n_averages"],
                     "healthy_median": float(np.median([r[name] for r in h])),
                     "cracked_median": float(np.median([r[name] for r in c])),
                     "value": auc, "goal": ">= 0.95" if name in ("fm4", "m6a") else "reported",
                     "holds": auc >= 0.95 if name in ("fm4", "m6a") else None})
    return rows


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    from run import _print_rows

    n = int(sys.argv[1]) if len(sys.argv) > 1 else SEEDS
    _print_rows(run(n, log=Path("/tmp") / "cmtools_validate_indicators_sim.json"))
