"""Shipped datasets: catalogue, name lookup, and regeneration from the catalogue's command."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from cmtools.cli import main
from cmtools.datasets import dataset, list_datasets, regenerate
from cmtools.errors import InputError
from cmtools.records import Record, read_record


def test_catalogue_lists_existing_files_made_by_cmtools():
    sets = list_datasets()
    assert len(sets) >= 3
    for d in sets:
        assert d.path.is_file(), d.name
        assert d.command.startswith("cmtools simulate ") and f"-o datasets/{d.file}" in d.command
        rec = Record.load(d.path)
        assert rec.metadata["source"] == "simulated"
        assert rec.metadata["drivetrain"] == d.drivetrain
        assert rec.ground_truth is not None and len(rec.ground_truth)


def test_a_dataset_name_stands_in_for_a_path(capsys):
    rec = read_record("srikanth2016-table1")
    assert rec.fs_hz == 1000 and rec.duration_s == pytest.approx(10.0)
    assert main(["datasets", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == [d.name for d in list_datasets()]
    with pytest.raises(InputError, match=r"^dataset: unknown dataset 'nope'; datasets are srikanth2016"):
        dataset("nope")


def test_regeneration_reproduces_the_shipped_file(tmp_path):
    """Within 1e-9 relative anywhere; bit for bit when run twice on the same machine."""
    name = "srikanth2016-steady"
    shipped = Record.load(dataset(name).path)
    a = regenerate(name, tmp_path / "a")
    b = regenerate(name, tmp_path / "b")
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    again = Record.load(a)
    assert again.names == shipped.names
    for n in shipped.names:
        ref = shipped[n]
        scale = max(np.max(np.abs(ref)), 1e-300)
        assert np.max(np.abs(again[n] - ref)) <= 1e-9 * scale, n
    pd_a, pd_b = again.ground_truth, shipped.ground_truth
    assert list(pd_a.name) == list(pd_b.name)
    np.testing.assert_allclose(pd_a.frequency_hz, pd_b.frequency_hz, rtol=1e-12)
