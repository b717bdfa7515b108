"""Make ``tests/reference/*.json`` from ``../shared/reference/*.json``: the papers' numbers
(values, units, names, table structure) without the prose (notes, descriptions, titles, flags).

Run ``python tests/reference/extract.py`` after the shared reference files change;
``tests/test_reference_shipped.py`` checks that the shipped files match.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: prose fields left out (the numbers do not depend on them)
PROSE = {"note", "notes", "description", "title", "venue", "turbine", "doi", "schema", "flag",
         "flags", "authors", "comment", "comments"}
SCHEMA = ("cmtools reference numbers v1: the numbers of ../shared/reference/<name>.json "
          "(values, units, names), prose left out; made by tests/reference/extract.py")


def extract(obj):
    """``obj`` without the prose fields, recursively."""
    if isinstance(obj, dict):
        return {k: extract(v) for k, v in obj.items() if k not in PROSE}
    if isinstance(obj, list):
        return [extract(v) for v in obj]
    return obj


def shipped_text(source: Path) -> str:
    data = extract(json.loads(source.read_text(encoding="utf-8")))
    return json.dumps({"schema": SCHEMA, **data}, indent=1, ensure_ascii=False) + "\n"


def main(shared: Path) -> int:
    for src in sorted((shared / "reference").glob("*.json")):
        (HERE / src.name).write_text(shipped_text(src), encoding="utf-8")
        print(f"wrote {HERE / src.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE.parents[2] / "shared"))
