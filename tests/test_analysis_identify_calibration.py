"""Reliability table of identify's confidence: of the matches reported at confidence c,
about a fraction c are right.

Population (built here, the truth exact): zhang2017-2mw records, the true speed up to 1 %
off the nominal; two of the three meshes with their 1x-3x, about half of the shaft
sidebands of their 1x, shaft3 1x/2x and shaft2 1x (amplitudes 0.05-1), and 15 tones at
random frequencies (20-2400 Hz), which a dense table matches tentatively. A match is right
when its peak is a tone put in and the line named is that tone's (or one at its frequency).
When written: below 0.5 0 of 31 right; 0.75-0.9: 0.89 right at mean confidence 0.82;
0.9-0.99: 1.00 at 0.98; >= 0.99: 1.00 at 0.9995 (8 records). The low bins are conservative
for this population; a population of isolated high shaft harmonics (gated at 0.2) would be
under-confident there: 81 % of 69 such matches were right in a trial.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cmtools.analysis.identify import identify
from cmtools.drivetrain import load_drivetrain
from cmtools.kinematics import frequency_table
from cmtools.records import Channel, Record

FS, SECONDS, RPM = 5000.0, 10.0, 1790.0


def _matches(seed, dt):
    rng = np.random.default_rng(seed)
    speed = RPM * (1 + rng.uniform(-0.01, 0.01))
    t2 = frequency_table(dt, speed).set_index("name")
    stages = list(rng.choice(["stage1", "stage2", "stage3"], 2, replace=False))
    pick = [f"{st}.mesh.{h}x" for st in stages for h in (1, 2, 3)]
    pick += [n for n in t2.index if t2.loc[n, "kind"] == "sideband"
             and any(n.startswith(f"{st}.mesh.1x") for st in stages) and rng.uniform() < 0.5]
    pick += ["shaft3.1x", "shaft3.2x", "shaft2.1x"]
    put = {n: float(t2.loc[n, "frequency_hz"]) for n in pick if 5 < t2.loc[n, "frequency_hz"] < 2400}
    n = int(FS * SECONDS)
    t = np.arange(n) / FS
    x = 0.01 * rng.standard_normal(n)
    for f in put.values():
        x += rng.uniform(0.05, 1.0) * np.sin(2 * np.pi * f * t + rng.uniform(0, 6))
    for f in rng.uniform(20, 2400, 15):
        x += rng.uniform(0.05, 1.0) * np.sin(2 * np.pi * f * t)
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], FS,
                 metadata={"speed_rpm": RPM})
    res = identify(rec, dt)
    res_hz = res.spectrum.resolution_hz
    fput, nput = np.array(list(put.values())), list(put)
    rows = []
    for r in res.peaks.itertuples():
        if not isinstance(r.match, str):
            continue
        d = np.abs(fput - r.frequency_hz)
        j = int(np.argmin(d))
        right = d[j] <= 2 * res_hz and (r.match == nput[j]
                                         or abs(r.line_frequency_hz - fput[j]) <= 2 * res_hz)
        rows.append({"confidence": float(r.confidence), "right": bool(right)})
    return rows


def test_reliability_table():
    dt = load_drivetrain("zhang2017-2mw")
    df = pd.DataFrame([row for seed in range(8) for row in _matches(seed, dt)])
    edges = [0.0, 0.5, 0.75, 0.9, 0.99, 1.0001]
    df["bin"] = pd.cut(df["confidence"], edges, right=False)
    table = df.groupby("bin", observed=True).agg(n=("right", "size"), right=("right", "mean"),
                                                 mean_confidence=("confidence", "mean"))
    print(table)
    low = table.iloc[0]
    assert low["n"] >= 10 and low["right"] <= 0.5          # below the threshold: not right
    for interval, row in table.iloc[1:].iterrows():
        if row["n"] >= 5:
            # binomial standard error of the fraction, plus 0.1 of calibration slack
            se = np.sqrt(max(row["mean_confidence"] * (1 - row["mean_confidence"]), 0.01) / row["n"])
            assert abs(row["right"] - row["mean_confidence"]) <= 2 * se + 0.1, (interval, row)
    reported = df[df["confidence"] >= 0.5]
    assert len(reported) >= 50
    assert reported["right"].mean() >= reported["confidence"].mean() - 0.05
