"""Benchmark: modes + Campbell crossings + risk for the 18-DOF model over 500 speeds.

Model: the ``srikanth2016`` torsional-lateral model of :mod:`cmtools.dynamics` (8 rotations
+ 10 translations, planets lumped in phase). If cmtools.dynamics cannot build it, a
synthetic 18-mode set (log-spaced 1-2000 Hz, random energy shares, seed 0) is used and the
rows say so.

Yardstick (same process): the grid reading most Campbell tools do -- evaluate every line on
500 speeds and find sign changes of ``f_line - f_n``. cmtools computes ``n* = f_n / slope``
exactly. With linear interpolation between grid points the grid is exact too (the lines are
straight), so the rows report its time and the error of reading the nearest grid speed
(what a plot-based reading does).

Run: ``python benchmarks/bench_campbell.py``. Printed, never asserted.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

N_SPEEDS = 500


def _median_time(fn, repeat: int = 5):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _synthetic_modes(n: int = 18):
    rng = np.random.default_rng(0)
    comps = ["rotor", "carrier", "planets", "sun", "gear1", "gear2", "gear3", "generator"]
    springs = ["shaft.rotor", "stage1.sun_planet1", "stage1.ring_planet1", "stage2.mesh",
               "stage3.mesh", "shaft.shaft3"]
    ke = rng.dirichlet(np.ones(len(comps)), n)
    se = rng.dirichlet(np.ones(len(springs)), n)
    return {"frequencies_hz": np.geomspace(1.0, 2000.0, n),
            "kinetic_energy_share": dict(zip(comps, ke.T)),
            "strain_energy_share": dict(zip(springs, se.T))}


def _grid_crossings(slopes, freqs, speeds):
    """Yardstick: crossings read off a speed grid (sign change + linear interpolation)."""
    lines = slopes[:, None] * speeds[None, :]                        # lines x speeds
    out = []
    for f in freqs:
        d = lines - f
        i, k = np.nonzero(np.signbit(d[:, :-1]) != np.signbit(d[:, 1:]))
        n0, n1 = speeds[k], speeds[k + 1]
        d0, d1 = d[i, k], d[i, k + 1]
        out.append((i, n0 - d0 * (n1 - n0) / (d1 - d0)))
    return out


def run() -> list[dict]:
    """Time modes, crossings + risk, and the grid yardstick; return one dict per row."""
    from cmtools.drivetrain import load_drivetrain
    from cmtools.screening import campbell

    dt = load_drivetrain("srikanth2016")
    rows = []
    try:
        from cmtools.dynamics import modes, torsional_lateral_model

        t_modes, modal = _median_time(lambda: modes(torsional_lateral_model(dt)))
        source = f"cmtools.dynamics srikanth2016 torsional-lateral, {modal.n_modes} DOF"
        rows.append({"step": "model + modes", "seconds": t_modes, "modes": source})
    except Exception as exc:                          # pragma: no cover - fallback
        modal = _synthetic_modes()
        source = f"synthetic 18-mode set (dynamics unavailable: {exc})"
    t_cb, res = _median_time(lambda: campbell(dt, modal))
    slopes = np.array([e.slope_hz_per_rpm for e in res.excitations])
    freqs = res.modes.frequencies_hz
    speeds = np.linspace(*res.speed_range_rpm, N_SPEEDS)
    t_grid, grid = _median_time(lambda: _grid_crossings(slopes, freqs, speeds))
    t_lines, frame = _median_time(lambda: res.lines_frame(n_speeds=N_SPEEDS))
    exact = {(c.excitation, c.mode): c.crossing_speed_rpm for c in res.crossings}
    names = [e.name for e in res.excitations]
    errs, near, n_grid = [], [], 0
    for j, (i, n_est) in enumerate(grid):
        for ii, n in zip(i, n_est):
            n_grid += 1
            key = (names[ii], res.modes.orders[j])
            if key in exact:
                errs.append(abs(n - exact[key]))
                near.append(np.min(np.abs(speeds - exact[key])))
    n_cross = len(res.crossings)
    rows.append({"step": "campbell: exact crossings + risk", "seconds": t_cb,
                 "lines": len(slopes), "modes": len(freqs), "crossings": n_cross,
                 "risks": len(res.verdicts("risk")), "source": source})
    rows.append({"step": f"yardstick: grid of {N_SPEEDS} speeds, sign changes",
                 "seconds": t_grid, "crossings": n_grid,
                 "max_error_interpolated_rpm": max(errs) if errs else float("nan"),
                 "max_error_nearest_grid_rpm": max(near) if near else float("nan"),
                 "ratio_campbell_over_grid": t_cb / t_grid})
    rows.append({"step": f"lines on {N_SPEEDS} speeds (lines_frame)", "seconds": t_lines,
                 "rows": len(frame)})
    total = sum(r["seconds"] for r in rows if r["step"] in ("model + modes",
                                                            "campbell: exact crossings + risk"))
    rows.append({"step": f"total: modes + campbell + risk + lines on {N_SPEEDS} speeds",
                 "seconds": total + t_lines})
    return rows


if __name__ == "__main__":
    for row in run():
        print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in row.items()))
