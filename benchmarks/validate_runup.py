"""Validation of ``cmtools runup`` on a simulated run-up (``make validate``; issue 14).

Record: ``cmtools.simulation.simulate("srikanth2016", 160 s, 2048 Hz, seed 3,
excitation=Excitation.field(), sensors="cms", speed_profile=ramp_profile(12, 20, 160))`` -- the
rotor ramps 12 -> 20 rpm at 0.05 rpm/s. It is stripped to what a field system records before the
analysis: the five CMS housing accelerometers and the rotor tacho (``rotor/pulse``, once per
turn); no speed channel, no DOF channels, no internal channels, no metadata and no ground truth.
``runup(record, "srikanth2016", channel="all")`` analyses it.

Predicted crossings: ``cmtools.screening.campbell("srikanth2016")`` (the model's modes against
its default excitation lines: rotor nP, shaft 1-3x, mesh 1-3x, planet pass), kept when their
speed lies in the record's analysed speed range (from the tacho, as the tool reports it) and
their frequency in the tool's band (1 Hz .. 0.4 fs). The simulator (its ground truth, read for
annotation only) excites the mesh harmonics (rectangular mesh stiffness, field tooth errors),
shaft 1x (pitch transmission error) and rotor 3P (rotational sampling), not rotor 6P: each row
says whether its line is one the simulator put in. Each is scored:

- ``found``: a resonance row of that excitation within 2 % of the predicted speed and 1 % of the
  mode's frequency (issue 14's tolerances);
- ``not observed``: no such row, and the tool lists the crossing as ``not observed``;
- ``unaccounted``: neither (goal: none).

Rows (seed 3 at 2048 Hz and at 2560 Hz, where the band holds the 864-980 Hz modes too; then
seeds 4-6 at 2048 Hz as counts): the per-crossing table (printed), the share found, the
unaccounted count, resonances no model mode explains (within 3 %; sensor-path modes such as the
bedplate's 150 Hz are expected there), and a wrong-model control: the same record against the
model's frequencies x 1.05, whose crossings must not be found as often (goal: at most half of
the true model's share).
"""

from __future__ import annotations

import os
import sys
import time
import types

import numpy as np

DRIVETRAIN = "srikanth2016"
FS = 2048.0
RAMP = (12.0, 20.0, 160.0)
SEED = 3
CMS = ("main_bearing", "planetary_ring", "ims_bearing", "hss_bearing", "generator_de")


def field_record(duration_s: float = RAMP[2], fs_hz: float = FS):
    """The simulated run-up with only the CMS accelerometers and the rotor tacho, and (apart,
    for scoring only) the simulator's ground-truth table."""
    from cmtools.records import Record
    from cmtools.simulation import Excitation, ramp_profile, simulate

    rate = (RAMP[1] - RAMP[0]) / RAMP[2]
    sim = simulate(DRIVETRAIN, duration_s, fs_hz, SEED, excitation=Excitation.field(),
                   sensors="cms",
                   speed_profile=ramp_profile(RAMP[0], RAMP[0] + rate * duration_s, duration_s))
    keep = [c.name for c in sim.channels
            if c.name.split("/")[0] in CMS and c.quantity == "acceleration"] + ["rotor/pulse"]
    return Record.from_arrays({n: sim.channel(n).data for n in keep}, sim.fs_hz), \
        sim.ground_truth


def excited_lines(truth):
    """Line names the simulator put in (ground truth, scoring only): ``stage1.mesh.2x``..."""
    if truth is None:
        return None
    t = truth[truth.excited.astype(bool)]
    return set(t.name[t.kind.isin(["mesh", "shaft", "rotor", "planet"])])


def score(res, crossings, speed_tol=0.02, frequency_tol=0.01, excited=None):
    """One row per predicted crossing ``(excitation, mode, f_n, n*)``; ``excited`` (the
    simulator's excited line names) only annotates the rows."""
    df = res.to_frame()
    reso = df[df.label == "resonance"]
    nob = df[df.label == "not observed"]
    out = []
    for name, mode, fn, ns in crossings:
        r = reso[(reso.excitation == name)
                 & (abs(reso.speed_rpm - ns) <= speed_tol * ns)
                 & (abs(reso.frequency_hz - fn) <= frequency_tol * fn)]
        row = {"excitation": name, "mode": mode, "predicted_hz": round(fn, 3),
               "predicted_rpm": round(ns, 4)}
        if excited is not None:
            row["line_excited_by_simulator"] = name in excited
        if len(r):
            best = r.iloc[int(np.argmin(abs(r.frequency_hz - fn) / fn
                                        + abs(r.speed_rpm - ns) / ns))]
            row.update(status="found", found_hz=round(float(best.frequency_hz), 3),
                       found_rpm=round(float(best.speed_rpm), 4),
                       frequency_err_pct=round(100 * (best.frequency_hz - fn) / fn, 3),
                       speed_err_pct=round(100 * (best.speed_rpm - ns) / ns, 3),
                       damping_ratio=round(float(best.damping_ratio), 4),
                       sweep_ratio=round(float(best.get("sweep_ratio", np.nan)), 3),
                       channel=best.get("channel"))
        else:
            listed = nob[(nob.excitation == name)
                         & (abs(nob.predicted_speed_rpm - ns) <= 1e-6 * ns)
                         & (abs(nob.model_frequency_hz - fn) <= 1e-6 * fn)]
            row["status"] = "not observed" if len(listed) else "unaccounted"
        out.append(row)
    return out


def run(duration_s: float | None = None) -> list[dict]:
    T = float(duration_s or os.environ.get("RUNUP_VALIDATE_S", RAMP[2]))
    out = _run_one(T, FS, control=True)
    # 2560 Hz: the band (0.4 fs = 1024 Hz) then holds the five crossings of the 864-980 Hz
    # modes with stage3.mesh.3x as well
    out += _run_one(T, 2560.0, control=False)
    out.append(_seeds(T, (4, 5, 6)))
    return out


def _seeds(T, seeds):
    """The 2048 Hz record with other turbulence / tooth-error seeds: counts only."""
    global SEED
    from cmtools.oma import runup
    from cmtools.screening import campbell

    camp = campbell(DRIVETRAIN, speed_range_rpm=(RAMP[0], RAMP[1]))
    keep, per = SEED, []
    try:
        for seed in seeds:
            SEED = seed
            rec, _ = field_record(T, FS)
            res = runup(rec, DRIVETRAIN, channel="all")
            lo_n, hi_n = float(np.min(res.speed_rpm)), float(np.max(res.speed_rpm))
            rows = score(res, [(c.excitation, c.mode, c.natural_frequency_hz,
                                c.crossing_speed_rpm) for c in camp.crossings
                               if lo_n < c.crossing_speed_rpm < hi_n
                               and 1.0 <= c.natural_frequency_hz <= 0.4 * FS])
            found = [r for r in rows if r["status"] == "found"]
            per.append((seed, len(found), len(rows),
                        sum(r["status"] == "unaccounted" for r in rows),
                        max((abs(r["speed_err_pct"]) for r in found), default=0.0),
                        max((abs(r["frequency_err_pct"]) for r in found), default=0.0)))
    finally:
        SEED = keep
    return {"record": f"2048 Hz, seeds {', '.join(str(s) for s in seeds)}",
            "figure": "found / predicted per seed: "
                      + ", ".join(f"{f}/{n}" for _, f, n, _, _, _ in per),
            "worst_speed_err_pct": round(max(p[4] for p in per), 3),
            "worst_frequency_err_pct": round(max(p[5] for p in per), 3),
            "goal": "0 unaccounted", "holds": all(p[3] == 0 for p in per)}


def _run_one(T, fs_hz, control):
    from cmtools.oma import runup
    from cmtools.screening import campbell

    t0 = time.perf_counter()
    rec, truth = field_record(T, fs_hz)
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = runup(rec, DRIVETRAIN, channel="all")
    t_run = time.perf_counter() - t0
    lo_n, hi_n = float(np.min(res.speed_rpm)), float(np.max(res.speed_rpm))
    camp = campbell(DRIVETRAIN, speed_range_rpm=(RAMP[0], RAMP[1]))
    crossings = [(c.excitation, c.mode, c.natural_frequency_hz, c.crossing_speed_rpm)
                 for c in camp.crossings
                 if lo_n < c.crossing_speed_rpm < hi_n and 1.0 <= c.natural_frequency_hz
                 <= 0.4 * fs_hz]
    rows = score(res, crossings, excited=excited_lines(truth))
    print(f"-- {fs_hz:g} Hz --", flush=True)
    for r in rows:
        print(r, flush=True)
    found = [r for r in rows if r["status"] == "found"]
    lost = [r for r in rows if r["status"] == "unaccounted"]
    out = [{"record": f"srikanth2016 run-up {RAMP[0]:g}->{RAMP[0] + T * 0.05:g} rpm, {T:g} s, "
                      f"{fs_hz:g} Hz, CMS accelerometers + rotor tacho",
            "figure": f"{len(found)} of {len(rows)} predicted crossings in "
                      f"{lo_n:.2f}-{hi_n:.2f} rpm, 1-{0.4 * fs_hz:g} Hz found within 2 % "
                      "speed / 1 % frequency",
            "share": round(len(found) / max(1, len(rows)), 3),
            "worst_speed_err_pct": max((abs(r["speed_err_pct"]) for r in found), default=None),
            "worst_frequency_err_pct": max((abs(r["frequency_err_pct"]) for r in found),
                                           default=None),
            "not_observed": [f"{r['excitation']} x mode {r['mode']} ({r['predicted_hz']:g} Hz "
                             f"@ {r['predicted_rpm']:g} rpm"
                             + ("" if r.get("line_excited_by_simulator", True)
                                else ", line not excited by the simulator") + ")"
                             for r in rows if r["status"] == "not observed"],
            "simulate_s": round(t_sim, 1), "runup_s": round(t_run, 1)},
           {"figure": f"{len(lost)} predicted crossings neither found nor reported "
                      "'not observed'", "goal": "0", "holds": not lost,
            "unaccounted": [(r["excitation"], r["mode"]) for r in lost]}]
    df = res.resonances()
    free = df[df.model_mode.isna()]
    out.append({"figure": f"{free.frequency_hz.round(1).nunique()} resonance frequencies with "
                          "no model mode within 3 %",
                "frequencies_hz": sorted(free.frequency_hz.round(1).unique().tolist())})
    if not control:
        return out
    # wrong-model control: the model's frequencies x 1.05
    from cmtools.oma.record import _model
    from cmtools.drivetrain import load_drivetrain

    m = _model(load_drivetrain(DRIVETRAIN), None)
    wrong = types.SimpleNamespace(frequency_hz=np.asarray(m.frequency_hz) * 1.05,
                                  rigid=np.asarray(m.rigid))
    res_w = runup(rec, DRIVETRAIN, channel="all", model=wrong)
    cross_w = [(n, j + 1, f, f / s) for n, (s, _) in res_w.tracks.items()
               for j, f in enumerate(wrong.frequency_hz)
               if not wrong.rigid[j] and lo_n < f / s < hi_n and 1.0 <= f <= 0.4 * fs_hz]
    rows_w = score(res_w, cross_w)
    fw = sum(r["status"] == "found" for r in rows_w)
    share_w = fw / max(1, len(rows_w))
    out.append({"control": "model frequencies x 1.05",
                "figure": f"{fw} of {len(rows_w)} crossings of the wrong model found",
                "share": round(share_w, 3), "goal": "<= half the true model's share",
                "holds": share_w <= 0.5 * out[0]["share"]})
    return out


if __name__ == "__main__":
    for row in run(float(sys.argv[1]) if len(sys.argv) > 1 else None):
        print(row)
