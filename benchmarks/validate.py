"""Run every statistical validation (``make validate``) and print its measured figures.

Heavy checks that do not fit the test suite's time budget (ROC over many seeds, fleets,
run-ups, long records) live in ``benchmarks/validate_*.py``. Each exposes
``run() -> list[dict]``: one row per measured figure, with the figure, the goal it is
compared against (from the issue or a paper) and whether it holds. The README states the
figures. Exit status 1 when any row says ``holds = False``.

Usage: ``python benchmarks/validate.py [NAME ...]`` (e.g. ``indicators oma``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from run import _load, _print_rows  # noqa: E402  (same folder)


def main(argv: list[str]) -> int:
    wanted = set(argv)
    paths = sorted(HERE.glob("validate_*.py"))
    if wanted:
        paths = [p for p in paths if p.stem[len("validate_"):] in wanted]
    failed = 0
    for path in paths:
        print(f"\n== {path.stem} ==", flush=True)
        t0 = time.perf_counter()
        rows = _load(path).run()
        _print_rows(rows)
        failed += sum(1 for row in rows if row.get("holds") is False)
        print(f"({time.perf_counter() - t0:.1f} s)", flush=True)
    if not paths:
        print("no validate_*.py scripts found")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
