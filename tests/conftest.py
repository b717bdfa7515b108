"""Shared test fixtures.

``shared_dir`` is the project's ``../shared`` folder (real bearing records). On a user's
machine it is absent: tests that need it skip with that reason. ``reference`` gives the
papers' numbers shipped in ``tests/reference`` (always there).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("CMTOOLS_SHARED", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"../shared not found at {SHARED}: reference data and real records are "
                    "only available in the development workplace")
    return SHARED


#: the papers' reference numbers, shipped with the tests (tests/reference/extract.py)
REFERENCE = Path(__file__).resolve().parent / "reference"


@pytest.fixture(scope="session")
def reference():
    """Load a seed paper's reference numbers by short name, e.g.
    ``reference('seed002_zhang2017')``: the shipped ``tests/reference/<name>.json`` (the
    numbers of ``../shared/reference/<name>.json``), so the paper checks run on a clone."""

    def load(name: str) -> dict:
        path = REFERENCE / f"{name}.json"
        if not path.is_file():
            raise FileNotFoundError(f"reference numbers {path} are not shipped; run "
                                    "tests/reference/extract.py")
        return json.loads(path.read_text(encoding="utf-8"))

    return load


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory):
    """One run of ``cmtools demo`` shared by the tests that check what it prints and writes:
    ``(completed_process, output_folder)``."""
    out = tmp_path_factory.mktemp("demo") / "demo"
    res = subprocess.run([sys.executable, "-m", "cmtools", "demo", "-o", str(out)],
                         capture_output=True, text=True, timeout=300)
    return res, out


@pytest.fixture(scope="session")
def srikanth_60s():
    """One 60 s, 2048 Hz simulation of ``srikanth2016`` (seed 1), shared by the report and
    the field-like identification tests (it takes about a minute on one core)."""
    from cmtools.simulation import simulate

    return simulate("srikanth2016", 60.0, 2048.0, 1)
