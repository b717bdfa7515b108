"""Benchmark: wall time of a 20-record fleet batch with 1 and 2 local workers.

Run as a script (``python benchmarks/bench_batch.py``) or call :func:`run`. The goal of
issue 6 is ``t(2 workers) / t(1 worker) <= 0.6`` on a 2-core machine; both runs happen in
the same process one after the other, so compare the ratio, not absolute times (shared
machines are noisy).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

N_RECORDS = 20


def _one(folder: Path, out: Path, workers: int) -> float:
    from cmtools.batch import run_batch

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    res = run_batch(folder, "srikanth2016", out, workers=workers, skip_complete=False)
    wall = time.perf_counter() - t0
    assert res.n_errors == 1, res.n_errors
    return wall


def run(n_records: int = N_RECORDS, repeats: int = 1) -> list[dict]:
    """Time the batch with 1 and 2 workers; return rows ``{case, workers, wall_s, ratio}``.

    Parameters
    ----------
    n_records : int
        Records in the fleet (one of them corrupt).
    repeats : int
        Runs per case; the best is kept.
    """
    from cmtools.batch._synthetic import synthetic_fleet

    with tempfile.TemporaryDirectory(prefix="cmtools-bench-batch-") as tmp:
        tmp = Path(tmp)
        synthetic_fleet(tmp / "fleet", n_records, corrupt=1, duration_s=4.0, fs_hz=2048.0)
        _one(tmp / "fleet", tmp / "warm", 1)        # imports, numba caches, font cache
        times = {}
        for workers in (1, 2):
            times[workers] = min(_one(tmp / "fleet", tmp / f"out{workers}", workers)
                                 for _ in range(repeats))
    ratio = times[2] / times[1]
    return [
        {"case": f"batch {n_records} records", "workers": 1, "wall_s": round(times[1], 3),
         "per_record_s": round(times[1] / n_records, 3), "ratio": 1.0},
        {"case": f"batch {n_records} records", "workers": 2, "wall_s": round(times[2], 3),
         "per_record_s": round(times[2] / n_records, 3), "ratio": round(ratio, 3),
         "goal": "ratio <= 0.6", "met": ratio <= 0.6},
    ]


if __name__ == "__main__":
    rows = run(repeats=int(sys.argv[1]) if len(sys.argv) > 1 else 1)
    for r in rows:
        print("  ".join(f"{k}={v}" for k, v in r.items()))
