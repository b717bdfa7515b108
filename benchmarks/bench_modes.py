"""Benchmark: assembly and modal analysis of the 18-DOF seed 003 torsional-lateral model.

Rows: median times of model assembly (``torsional_lateral_model``), full ``modes()`` (undamped
eigh, damped state-space eig, MAC matching, energy shares, labels) and the yardstick measured in
the same process: a bare ``scipy.linalg.eigh(K, M)`` of the same matrices. The Campbell part
(modes x excitations over 500 speeds, risk) is the screening benchmark
(``benchmarks/bench_campbell.py``); :func:`campbell_hook` runs it on this model's modes when
``cmtools.screening`` is importable.

Run: ``python benchmarks/bench_modes.py``. Printed, never asserted.
"""

from __future__ import annotations

import statistics
import time

import scipy.linalg


def _median(fn, repeat: int = 7):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def campbell_hook(res, drivetrain, n_speeds: int = 500):
    """Time the screening engineer's Campbell + risk on ``res`` (None if unavailable)."""
    try:
        from cmtools.screening import campbell
    except ImportError:
        return None
    op = drivetrain.operating
    t, _ = _median(lambda: campbell(drivetrain, res, speed_range_rpm=(op.cut_in_rpm,
                                                                          op.cut_out_rpm)), 3)
    return t


def run() -> list[dict]:
    from cmtools.drivetrain import load_drivetrain
    from cmtools.dynamics import modes, torsional_lateral_model

    dt = load_drivetrain("srikanth2016")
    t_asm, model = _median(lambda: torsional_lateral_model(dt))
    t_eigh, _ = _median(lambda: scipy.linalg.eigh(model.K, model.M))
    t_modes, res = _median(lambda: modes(model))
    rows = [
        {"case": "yardstick: scipy.linalg.eigh(K, M), 18 DOF", "time_ms": 1e3 * t_eigh,
         "ratio": 1.0, "goal": "-"},
        {"case": "torsional_lateral_model(srikanth2016)", "time_ms": 1e3 * t_asm,
         "ratio": t_asm / t_eigh, "goal": "interactive (< 0.1 s)"},
        {"case": "modes(): frequencies, damping, shapes, energies, labels", "time_ms": 1e3 * t_modes,
         "ratio": t_modes / t_eigh, "goal": "interactive (< 0.1 s)"},
    ]
    try:
        t_c = campbell_hook(res, dt)
    except Exception as exc:            # the hook must not break this benchmark
        rows.append({"case": f"campbell hook failed: {type(exc).__name__}: {exc}"[:90],
                     "time_ms": None, "ratio": None, "goal": "-"})
    else:
        if t_c is not None:
            rows.append({"case": "campbell + risk on these modes (screening)", "time_ms": 1e3 * t_c,
                         "ratio": t_c / t_eigh, "goal": "see bench_campbell"})
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
