"""UFF 58 importer (pyuff): rate from the abscissa increment, quantity from the data type."""

from __future__ import annotations


import numpy as np
import pytest

from cmtools.errors import InputError
from cmtools.records import from_uff, read_record

pyuff = pytest.importorskip("pyuff", reason="pyuff not installed (pip install cmtools[uff])")


def _set(data, inc, node=5, direction=1, spec=12, label="g", func_type=1):
    n = len(data)
    return pyuff.prepare_58(
        func_type=func_type, rsp_node=node, rsp_dir=direction, ref_node=0, ref_dir=0, data=data,
        x=np.arange(n) * inc, id1=f"node {node} dir {direction}", abscissa_spacing=1, abscissa_min=0.0,
        abscissa_inc=inc, ordinate_spec_data_type=spec, ordinate_axis_units_lab=label,
        rsp_ent_name="pt", ref_ent_name="pt", num_pts=n, ord_data_type=4, abscissa_spec_data_type=17,
        orddenom_spec_data_type=0, z_axis_spec_data_type=0)


def _write(path, sets):
    u = pyuff.UFF(str(path))
    u.write_sets(sets, mode="overwrite")
    return path


def test_round_trip(tmp_path):
    rng = np.random.default_rng(13)
    ax, ay, tq = rng.normal(size=1024), rng.normal(size=1024), rng.normal(size=1024)
    path = _write(tmp_path / "r.uff", [_set(ax, 1 / 2048, direction=1), _set(ay, 1 / 2048, direction=2),
                                       _set(tq, 1 / 2048, node=9, direction=4, spec=13, label="N m")])
    r = read_record(path)
    assert r.fs_hz == 2048.0  # 6 printed digits of the step (2048.001 Hz), snapped and noted
    assert r.metadata["uff_fs_hz_printed"] == pytest.approx(2048.0, rel=1e-5)
    assert r.names == ("node5/acceleration/x", "node5/acceleration/y", "node9/torque/rx")
    # ASCII UFF keeps 12 significant digits
    np.testing.assert_allclose(r["node5/acceleration/y"], ay * 9.80665, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(r["node9/torque/rx"], tq, rtol=1e-11, atol=1e-11)
    assert r.metadata["unit_conversions"]["node5/acceleration/x"] == "g -> m/s^2 (x 9.80665)"
    assert r.metadata["uff_descriptions"]["node5/acceleration/x"] == "node 5 dir 1"


def test_names_option_and_non_time_sets(tmp_path):
    path = _write(tmp_path / "r.unv", [_set(np.ones(16), 0.001, label="")])
    r = from_uff(path, names=["hss/acceleration/z"])
    assert r.fs_hz == 1000.0 and r.names == ("hss/acceleration/z",)
    assert "hss/acceleration/z" in r.metadata["units_assumed"]
    with pytest.raises(InputError) as e:
        from_uff(path, names=["a/acceleration", "b/acceleration"])
    assert str(e.value).startswith("names: must be 1 names")
    frf = _write(tmp_path / "frf.uff", [_set(np.ones(16), 0.001, func_type=4)])
    with pytest.raises(InputError) as e:
        from_uff(frf)
    assert "time responses" in str(e.value)


def test_corrupt(tmp_path):
    path = _write(tmp_path / "r.uff", [_set(np.arange(400.0), 0.001)])
    text = path.read_text().splitlines()
    bad = tmp_path / "bad.uff"
    bad.write_text("\n".join(text[:9]) + "\n")
    with pytest.raises(InputError) as e:
        from_uff(bad)
    assert str(e.value).startswith("path: must") and "\n" not in str(e.value)
    junk = tmp_path / "junk.uff"
    junk.write_bytes(b"\x00\xff" * 100)
    with pytest.raises(InputError):
        from_uff(junk)
