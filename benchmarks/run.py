"""Run every benchmark (``make bench``) and print its rows.

Each ``benchmarks/bench_*.py`` exposes ``run() -> list[dict]``; the rows report measured
times as ratios against a yardstick measured in the same process (these machines are noisy),
together with the goal from the issue or ``../shared/PERFORMANCE.md``. Nothing is asserted.

Usage: ``python benchmarks/run.py [NAME ...]`` (e.g. ``simulation analysis``).
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    spec.loader.exec_module(module)
    return module


def _print_rows(rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(dict.fromkeys(k for row in rows for k in row))
    cells = [[("" if row.get(k) is None else (f"{row[k]:.4g}" if isinstance(row[k], float)
                                               else str(row[k]))) for k in keys] for row in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    print("  ".join(k.ljust(w) for k, w in zip(keys, widths)))
    for c in cells:
        print("  ".join(v.ljust(w) for v, w in zip(c, widths)))


def main(argv: list[str]) -> int:
    wanted = set(argv)
    paths = sorted(HERE.glob("bench_*.py"))
    if wanted:
        paths = [p for p in paths if p.stem[len("bench_"):] in wanted]
    for path in paths:
        print(f"\n== {path.stem} ==", flush=True)
        t0 = time.perf_counter()
        rows = _load(path).run()
        _print_rows(rows)
        print(f"({time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
