"""Validation of OMA on simulated srikanth2016 records (``make validate``; heavy).

Records: ``cmtools.simulation.simulate("srikanth2016", T, 2048 Hz, seed 7,
excitation=Excitation.field())`` with constant mesh stiffness (the linear mean model) and with
the default rectangular mesh stiffness; T = 600 s (``OMA_VALIDATE_S`` to change). OMA uses
the 18 DOF response channels (they map to model DOFs, so MAC pairing applies). The simulator's
ground truth only scores: the in-band modes are the elastic modes of
``modes(torsional_lateral_model("srikanth2016"))`` between 1 Hz and 0.4 fs.

Rows (goals from issue 14):
- linear record, SSI: share of in-band modes found within 0.5 % in frequency and 25 % in damping
  and paired with that model mode (goal >= 90 %);
- linear record, FDD: share of the modes separated from their neighbours by more than 5
  half-power bandwidths found within 0.5 % (goal 100 %);
- default record, SSI: share within 1 % (goal >= 70 %), and identified modes within 0.1 % of a
  mesh 1x-5x, shaft 1x-3x or rotor nP line with no model mode within 1 % of it (goal 0);
- pyOMA2 SSI-cov with its own clustering (hier_avg) on the linear record's first 120 s, band
  by band with the same filtering, decimation and block rows: largest frequency difference to
  cmtools' modes over the modes both find (goal <= 0.5 %).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

FS = 2048.0
DRIVETRAIN = "srikanth2016"


def _record(waveform, duration_s, cache=None):
    from cmtools.records import Record
    from cmtools.simulation import simulate
    from cmtools.simulation.excitation import Excitation

    if cache is not None:
        p = Path(cache) / f"oma_{waveform}_{int(duration_s)}.h5"
        if p.is_file():
            return Record.load(p)
    rec = simulate(DRIVETRAIN, duration_s, FS, 7, mesh_waveform=waveform,
                   excitation=Excitation.field())
    if cache is not None:
        rec.save(p)
    return rec


def _model():
    from cmtools.drivetrain import load_drivetrain
    from cmtools.dynamics import modes, torsional_lateral_model

    res = modes(torsional_lateral_model(load_drivetrain(DRIVETRAIN)))
    band = (~res.rigid) & (res.frequency_hz >= 1.0) & (res.frequency_hz <= 0.4 * FS)
    return res, np.flatnonzero(band)


def dof_channels(record):
    from cmtools.oma import channel_dofs
    from cmtools.oma.record import VIBRATION_QUANTITIES

    res, _ = _model()
    names = [c.name for c in record.channels if c.quantity in VIBRATION_QUANTITIES]
    return [n for n, d in zip(names, channel_dofs(names, res.dofs)) if d is not None]


def score(rows, res, idx, f_tol, z_tol=None):
    """Found in-band model modes: a `mode` row paired with it within the tolerances."""
    found = []
    for j in idx:
        fj, zj = res.frequency_hz[j], res.damping_ratio[j]
        ok = [r for r in rows if r["label"] == "mode" and r["model_mode"] == j + 1
              and abs(r["frequency_hz"] - fj) / fj <= f_tol
              and (z_tol is None or abs(r["damping_ratio"] - zj) / zj <= z_tol)]
        found.append(bool(ok))
    return np.array(found)


def on_lines(rows, record, res):
    """Identified modes within 0.1 % of a mesh 1-5x / shaft 1-3x / rotor nP line with no model
    mode within 1 % of that line."""
    from cmtools.drivetrain import load_drivetrain
    from cmtools.oma._lines import kinematic_lines

    dt = load_drivetrain(DRIVETRAIN)
    lines = [(n, f) for n, f in kinematic_lines(dt, record.metadata["speed_rpm"], max_hz=FS / 2)
             if ".mesh." in n and n.split(".")[-1] in ("1x", "2x", "3x", "4x", "5x")
             or n.startswith("shaft") or n.startswith("rotor.")]
    fm = res.frequency_hz[~res.rigid]
    bad = []
    for r in rows:
        if r["label"] != "mode":
            continue
        for n, f in lines:
            if abs(r["frequency_hz"] - f) <= 0.001 * f and np.min(np.abs(fm - f) / f) > 0.01:
                bad.append((r["frequency_hz"], n))
    return bad


def run(duration_s: float | None = None, cache: str | None = None) -> list[dict]:
    from cmtools.oma import natural_frequencies

    T = float(duration_s or os.environ.get("OMA_VALIDATE_S", 600))
    cache = cache or os.environ.get("OMA_VALIDATE_CACHE")
    res, idx = _model()

    class _Rows(list):
        def append(self, row):
            print(row, flush=True)
            super().append(row)

    out = _Rows()
    t0 = time.perf_counter()
    lin = _record("constant", T, cache)
    t_sim = time.perf_counter() - t0
    chans = dof_channels(lin)
    t0 = time.perf_counter()
    nf = natural_frequencies(lin, drivetrain=DRIVETRAIN, channels=chans)
    t_oma = time.perf_counter() - t0
    hit = score(nf.rows, res, idx, 0.005, 0.25)
    out.append({"record": f"constant mesh {T:g} s", "method": "ssi",
                "figure": f"{hit.sum()} of {len(idx)} in-band modes within 0.5 % / 25 %, paired",
                "share": round(hit.mean(), 3), "goal": ">= 0.9", "holds": hit.mean() >= 0.9,
                "missed_hz": np.round(res.frequency_hz[idx][~hit], 2).tolist(),
                "simulate_s": round(t_sim, 1), "oma_s": round(t_oma, 1)})
    # FDD on the same record: modes separated by more than 5 half-power bandwidths
    fd = natural_frequencies(lin, drivetrain=DRIVETRAIN, channels=chans, method="fdd",
                             resolution_hz=0.1)
    f_in, z_in = res.frequency_hz[idx], res.damping_ratio[idx]
    sep = np.array([np.min(np.abs(np.delete(f_in, k) - f_in[k])) > 5 * 2 * z_in[k] * f_in[k]
                    for k in range(len(idx))])
    ffd = np.array([r["frequency_hz"] for r in fd.rows if r["label"] == "mode"])
    got = np.array([ffd.size > 0 and np.min(np.abs(ffd - f)) / f <= 0.005 for f in f_in[sep]])
    out.append({"record": f"constant mesh {T:g} s", "method": "fdd",
                "figure": f"{got.sum()} of {sep.sum()} separated modes within 0.5 %",
                "share": round(float(got.mean()) if got.size else 1.0, 3), "goal": "1.0",
                "holds": bool(got.all())})
    # pyOMA2 on the same channels, its own clustering
    try:
        from threadpoolctl import threadpool_limits

        from _oma_peer import pyoma2_ssi_cov
        from bench_oma import compare

        # the first 120 s (pyOMA2 stacks the data block Hankel matrices in memory)
        y = np.stack([lin.channel(n).data[: int(120 * FS)] for n in chans])
        bands = nf.result.bands
        worst, both = 0.0, 0
        for b in bands:
            from cmtools.oma.ssi import _prepare

            yb = _prepare((y - y.mean(1, keepdims=True)) / y.std(1, keepdims=True), FS, b)
            try:
                with threadpool_limits(limits=1, user_api="blas"):
                    fp, _ = pyoma2_ssi_cov(yb, b["fs_hz"], br=b["block_rows"], ordmax=100,
                                           step=2, quick="hier_avg",
                                           freqlim=(b["low_hz"], b["high_hz"]))
            except Exception as exc:  # noqa: BLE001 - a peer failure is reported, not fatal
                print(f"pyOMA2 failed on band {b['low_hz']:.3g}-{b['high_hz']:.3g} Hz: {exc}",
                      flush=True)
                continue
            mine = [r["frequency_hz"] for r in nf.rows if b["low_hz"] <= r["frequency_hz"]
                    < b["high_hz"]]
            n, w = compare(np.array(mine), fp)
            both += n
            worst = max(worst, w)
        out.append({"record": f"constant mesh {T:g} s", "method": "pyOMA2 vs cmtools",
                    "figure": f"{both} modes both find, largest difference "
                              f"{100 * worst:.3f} %", "goal": "<= 0.5 %",
                    "holds": worst <= 0.005})
    except ImportError as exc:
        out.append({"method": "pyOMA2 vs cmtools", "figure": f"skipped ({exc})"})
    rect = _record("rectangular", T, cache)
    nr = natural_frequencies(rect, drivetrain=DRIVETRAIN, channels=chans)
    hit = score(nr.rows, res, idx, 0.01)
    out.append({"record": f"rectangular mesh {T:g} s", "method": "ssi",
                "figure": f"{hit.sum()} of {len(idx)} in-band modes within 1 %, paired",
                "share": round(hit.mean(), 3), "goal": ">= 0.7", "holds": hit.mean() >= 0.7,
                "missed_hz": np.round(res.frequency_hz[idx][~hit], 2).tolist()})
    bad = on_lines(nr.rows, rect, res)
    out.append({"record": f"rectangular mesh {T:g} s", "method": "ssi",
                "figure": f"{len(bad)} modes on a mesh/shaft/nP line without a model mode",
                "harmonics_labelled": sum(r["label"] == "harmonic" for r in nr.rows),
                "goal": "0", "holds": not bad, "on_lines": bad})
    return list(out)


if __name__ == "__main__":
    for row in run(float(sys.argv[1]) if len(sys.argv) > 1 else None,
                   sys.argv[2] if len(sys.argv) > 2 else None):
        print(row)
