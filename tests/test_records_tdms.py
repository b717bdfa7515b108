"""TDMS importer (npTDMS): rate from wf_increment, units from unit_string, start time."""

from __future__ import annotations


import numpy as np
import pytest

from cmtools.errors import InputError
from cmtools.records import from_tdms, read_record

nptdms = pytest.importorskip("nptdms", reason="npTDMS not installed (pip install cmtools[tdms])")
from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter  # noqa: E402


def _write(path, channels, root=None):
    with TdmsWriter(path) as w:
        objs = [RootObject(root or {"name": "run 1"})]
        groups = sorted({g for g, _, _, _ in channels})
        objs += [GroupObject(g) for g in groups]
        objs += [ChannelObject(g, c, d, properties=p) for g, c, d, p in channels]
        w.write_segment(objs)
    return path


def test_round_trip(tmp_path):
    rng = np.random.default_rng(11)
    a, tq, v = rng.normal(size=2048), 5.0 + rng.normal(size=2048), rng.normal(size=2048).astype(np.float32)
    props = {"wf_increment": 1 / 25600, "wf_start_time": np.datetime64("2024-05-01T12:00:00.250")}
    path = _write(tmp_path / "r.tdms", [
        ("Vibration", "HSS DE", a, {**props, "unit_string": "g"}),
        ("Vibration", "generator/torque", tq, {**props, "unit_string": "kNm"}),
        ("Vibration", "tacho", v, {**props, "unit_string": "V"}),
    ])
    r = read_record(path)
    assert r.fs_hz == pytest.approx(25600.0, rel=1e-12)
    assert r.start_time == "2024-05-01T12:00:00.250000Z"
    assert r.names == ("hss_de/acceleration", "generator/torque", "tacho/voltage")
    np.testing.assert_allclose(r["hss_de/acceleration"], a * 9.80665, rtol=1e-15)
    np.testing.assert_allclose(r["generator/torque"], tq * 1e3, rtol=1e-15)
    np.testing.assert_array_equal(r["tacho/voltage"], v.astype(np.float64))
    assert r.metadata["channel_sources"]["hss_de/acceleration"] == "Vibration/HSS DE"
    assert r.metadata["tdms_properties"]["name"] == "run 1"


def test_selection_and_overrides(tmp_path):
    x = np.arange(100.0)
    path = _write(tmp_path / "r.tdms", [("G", "a", x, {"wf_increment": 0.01}),
                                        ("G", "b", x, {"wf_increment": 0.02, "unit_string": "mm"})])
    with pytest.raises(InputError) as e:
        from_tdms(path, quantity={"G/a": "voltage"})
    assert str(e.value).startswith("channels: must share one sample rate")
    r = from_tdms(path, channels={"G/b": "gear3/displacement/x"})
    assert r.fs_hz == 50.0 and r["gear3/displacement/x"][1] == 1e-3
    with pytest.raises(InputError) as e:
        from_tdms(path, channels=["G/a"])
    assert str(e.value).startswith("quantity: required for TDMS channel 'G/a'")
    with pytest.raises(InputError) as e:
        from_tdms(path, channels=["G/zz"])
    assert str(e.value).startswith("channels: must be TDMS channels")


def test_fs_asked_when_absent(tmp_path):
    path = _write(tmp_path / "r.tdms", [("G", "a", np.zeros(10), {"unit_string": "N"})])
    with pytest.raises(InputError) as e:
        from_tdms(path)
    assert str(e.value) == "fs_hz: required for TDMS channels without wf_increment"
    assert from_tdms(path, fs_hz=10.0).names == ("a/force",)


def test_truncated_and_garbage(tmp_path):
    path = _write(tmp_path / "r.tdms", [("G", "a", np.arange(5000.0), {"wf_increment": 0.01, "unit_string": "V"})])
    for keep in (20, 200, 30000):
        bad = tmp_path / f"bad{keep}.tdms"
        bad.write_bytes(path.read_bytes()[:keep])
        with pytest.raises(InputError) as e:
            from_tdms(bad)
        assert str(e.value).startswith("path: must") and "\n" not in str(e.value)
    part = from_tdms(tmp_path / "bad30000.tdms", allow_truncated=True)
    assert 0 < part.n_samples < 5000 and part.metadata["tdms_truncated"]
    np.testing.assert_array_equal(part["a/voltage"], np.arange(part.n_samples, dtype=float))
