"""The shipped reference numbers (tests/reference) are those of ../shared/reference."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "reference"))
from extract import shipped_text  # noqa: E402


def test_every_reference_file_is_shipped():
    names = sorted(p.name for p in (HERE / "reference").glob("*.json"))
    assert names == ["seed000_zhang_li_du.json", "seed001_gambier2017.json",
                     "seed002_zhang2017.json", "seed003_srikanth2016.json",
                     "seed004_zhu2015.json", "vdi3834_zones.json"]
    for n in names:
        data = json.loads((HERE / "reference" / n).read_text(encoding="utf-8"))
        assert data["schema"].startswith("cmtools reference numbers v1")


def test_shipped_numbers_match_the_shared_reference(shared_dir):
    for src in sorted((shared_dir / "reference").glob("*.json")):
        shipped = (HERE / "reference" / src.name).read_text(encoding="utf-8")
        assert shipped == shipped_text(src), f"{src.name}: run tests/reference/extract.py"
