"""cmtools HDF5 record files: round trip, deterministic bytes, atomic writes, bad files."""

from __future__ import annotations

import json
import time

import h5py
import numpy as np
import pandas as pd
import pytest

from cmtools.errors import InputError
from cmtools.records import FORMAT_VERSION, Channel, Record, read_record
from cmtools.records import _hdf5


def _rec(n=5000):
    rng = np.random.default_rng(1)
    gt = pd.DataFrame({"name": ["stage1.mesh", "shaft3.1x", "rotor.3p"], "kind": ["mesh", "shaft", "rotor"],
                       "frequency_hz": [25.2, 29.8, 0.9], "harmonic": [1, 1, 3],
                       "amplitude": [0.3, np.nan, 1.0], "carrier": ["x", None, "y"],
                       "excited": [True, False, True]})
    return Record([Channel("hss/acceleration/y", rng.normal(size=n)),
                   Channel("generator/torque", 1e4 + rng.normal(size=n)),
                   Channel("stage2.mesh/internal_torque", rng.normal(size=n))],
                  fs_hz=2560.0, start_time="2024-05-01T12:00:00.125Z",
                  metadata={"speed_rpm": 1790.0, "source": "simulated", "drivetrain": "zhang2017-2mw",
                            "simulation": {"dt_s": 5e-5, "seed": 7, "notes": "ünïcode ok"}},
                  ground_truth=gt)


@pytest.mark.parametrize("compression", ["lzf", None, "gzip"])
def test_round_trip(tmp_path, compression):
    r = _rec()
    path = r.save(tmp_path / "r.h5", compression=compression)
    back = Record.load(path)
    assert back == r
    assert back.names == r.names  # order kept (HDF5 lists groups alphabetically)
    np.testing.assert_array_equal(back["generator/torque"], r["generator/torque"])
    gt = back.ground_truth
    assert gt["harmonic"].dtype == np.int64 and gt["excited"].dtype == bool
    assert gt["carrier"].isna().tolist() == [False, True, False] and np.isnan(gt["amplitude"][1])
    assert gt["carrier"][0] == "x" and gt["name"].tolist() == ["stage1.mesh", "shaft3.1x", "rotor.3p"]
    assert read_record(path) == r


def test_layout_is_as_documented(tmp_path):
    path = _rec().save(tmp_path / "r.h5")
    with h5py.File(path, "r") as f:
        assert f.attrs["cmtools_format"] == "cmtools-record"
        assert f.attrs["format_version"] == FORMAT_VERSION == 1
        assert f.attrs["fs_hz"] == 2560.0 and f.attrs["n_samples"] == 5000
        assert json.loads(f.attrs["channels"])[0] == "hss/acceleration/y"
        assert json.loads(f.attrs["metadata"])["speed_rpm"] == 1790.0
        ds = f["channels/hss:acceleration:y"]
        assert ds.attrs["quantity"] == "acceleration" and ds.attrs["unit"] == "m/s^2"
        assert ds.dtype == np.float64 and ds.chunks is not None and ds.compression == "lzf"
        assert f["ground_truth"]["0000"].attrs["name"] == "name"


def test_ground_truth_text_is_compact_and_reads_back(tmp_path):
    """Text columns are fixed-length UTF-8, gzip-compressed: 20 000 repetitive names (like a
    simulator's ground truth) take 53 kB where variable-length strings took 1.3 MB of file
    (measured when written); non-ASCII text and an empty table survive."""
    n = 20000
    gt = pd.DataFrame({"name": [f"stage{k % 3 + 1}.mesh.{k % 40}x-stage2.load.{k % 7}"
                                for k in range(n)],
                       "kind": ["sideband"] * (n - 1) + ["ünïcode"],
                       "frequency_hz": np.linspace(0.1, 500.0, n)})
    rec = Record([Channel("hss/acceleration/y", np.zeros(64))], fs_hz=64.0, ground_truth=gt)
    back = Record.load(rec.save(tmp_path / "r.h5"))
    pd.testing.assert_frame_equal(back.ground_truth[gt.columns], gt, check_dtype=False)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        ds = f["ground_truth"]["0000"]
        assert ds.dtype.kind == "S" and ds.compression == "gzip"
        assert ds.id.get_storage_size() < 0.15 * n * ds.dtype.itemsize
    empty = Record([Channel("hss/acceleration/y", np.zeros(64))], fs_hz=64.0,
                   ground_truth=gt.iloc[:0])
    assert len(Record.load(empty.save(tmp_path / "e.h5")).ground_truth) == 0


def test_reads_variable_length_ground_truth_text(tmp_path):
    """Files written before the fixed-length layout (variable-length UTF-8) still read."""
    path = _rec().save(tmp_path / "r.h5")
    with h5py.File(path, "r+") as f:
        grp = f["ground_truth"]
        for key in list(grp):
            if grp[key].attrs["kind"] in ("str", "json"):
                name, kind = grp[key].attrs["name"], grp[key].attrs["kind"]
                vals = [v.decode() for v in grp[key][()]]
                del grp[key]
                ds = grp.create_dataset(key, data=np.array(vals, dtype=h5py.string_dtype()))
                ds.attrs["name"], ds.attrs["kind"] = name, kind
    back = read_record(path)
    assert back.ground_truth["name"].tolist() == ["stage1.mesh", "shaft3.1x", "rotor.3p"]
    assert back.ground_truth["carrier"].isna().tolist() == [False, True, False]


def test_select_channels_on_load(tmp_path):
    path = _rec().save(tmp_path / "r.h5")
    r = Record.load(path, names=["generator/torque"])
    assert r.names == ("generator/torque",)
    with pytest.raises(InputError) as e:
        Record.load(path, names=["rotor/speed"])
    assert "names:" in str(e.value) and "generator/torque" in str(e.value)


def test_same_record_twice_gives_identical_bytes(tmp_path):
    r = _rec()
    a = r.save(tmp_path / "a.h5").read_bytes()
    time.sleep(1.1)  # HDF5 object timestamps have 1 s resolution
    b = r.save(tmp_path / "b.h5").read_bytes()
    assert a == b


def test_crash_while_writing_leaves_no_file(tmp_path, monkeypatch):
    r = _rec()
    target = tmp_path / "r.h5"
    calls = []

    def boom(grp, ch, n, compression):
        calls.append(ch.name)
        if len(calls) == 2:
            raise KeyboardInterrupt  # Ctrl-C half-way through the channels

    monkeypatch.setattr(_hdf5, "write_channel", boom)
    with pytest.raises(KeyboardInterrupt):
        r.save(target)
    assert list(tmp_path.iterdir()) == []  # neither the target nor a temporary file


def test_crash_keeps_the_previous_file(tmp_path, monkeypatch):
    target = _rec().save(tmp_path / "r.h5")
    before = target.read_bytes()

    def boom(*args):
        raise RuntimeError("disk full")

    monkeypatch.setattr(_hdf5, "write_channel", boom)
    with pytest.raises(RuntimeError):
        _rec(n=100).save(target)
    assert target.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["r.h5"]


def test_bad_compression(tmp_path):
    with pytest.raises(InputError) as e:
        _rec().save(tmp_path / "r.h5", compression="zstd")
    assert str(e.value).startswith("compression:")


def test_not_a_cmtools_file(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3.0)
    with pytest.raises(InputError) as e:
        Record.load(path)
    assert "cmtools_format" in str(e.value) and "\n" not in str(e.value)


def test_newer_format_version(tmp_path):
    path = _rec().save(tmp_path / "r.h5")
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = np.int64(2)
    with pytest.raises(InputError) as e:
        Record.load(path)
    assert str(e.value).startswith("format_version: must be <= 1") and "upgrade" in str(e.value)


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9])
def test_truncated_file(tmp_path, keep):
    data = _rec().save(tmp_path / "r.h5").read_bytes()
    bad = tmp_path / "bad.h5"
    bad.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(InputError) as e:
        Record.load(bad)
    assert str(e.value).startswith("path: must be") and "\n" not in str(e.value)


def test_garbage_and_missing(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not an hdf5 file at all" * 10)
    with pytest.raises(InputError) as e:
        Record.load(bad)
    assert "HDF5" in str(e.value)
    with pytest.raises(InputError) as e:
        Record.load(tmp_path / "missing.h5")
    assert "existing file" in str(e.value)


def test_format_md_lists_every_quantity_with_its_unit():
    from pathlib import Path

    import cmtools.records as records

    text = (Path(records.__file__).parent / "FORMAT.md").read_text()
    for quantity, unit in records.QUANTITIES.items():
        assert f"| {quantity} | {unit} |" in text, quantity


def test_chunks_tile_the_channel(tmp_path):
    n = (1 << 17) * 2 + 10
    r = Record([Channel("a/torque", np.arange(n, dtype=float))], 1.0)
    with h5py.File(r.save(tmp_path / "r.h5", compression=None), "r") as f:
        chunk = f["channels/a:torque"].chunks[0]
    assert chunk <= 1 << 17 and 3 * chunk >= n > 2 * chunk


def test_save_refuses_other_suffixes(tmp_path):
    with pytest.raises(InputError) as e:
        _rec().save(tmp_path / "r.csv")
    assert str(e.value).startswith("path: must end in .h5 or .hdf5")
    assert list(tmp_path.iterdir()) == []
