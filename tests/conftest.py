"""Shared test fixtures.

``shared_dir`` is the project's ``../shared`` folder (papers' reference numbers, real
bearing records). On a user's machine it is absent: tests that need it skip with that reason.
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


@pytest.fixture(scope="session")
def reference(shared_dir):
    """Load a seed paper's reference JSON by short name, e.g. ``reference('seed002_zhang2017')``."""

    def load(name: str) -> dict:
        path = shared_dir / "reference" / f"{name}.json"
        if not path.is_file():
            pytest.skip(f"reference file {path} not found")
        return json.loads(path.read_text())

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
