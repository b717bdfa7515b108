"""MATLAB importer: v5 (scipy.io.savemat), v7.3 (HDF5), and the real CWRU / MFPT files."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from cmtools.errors import InputError
from cmtools.records import from_mat, read_record

G = 9.80665


def test_v5_round_trip_generic(tmp_path):
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=4000), rng.normal(size=4000)
    path = tmp_path / "r.mat"
    scipy.io.savemat(path, {"acc_x": a[:, None], "acc_y": b, "fs": 20480.0, "rpm": 1790.0,
                            "note": "bench run 3", "short": np.arange(5.0)})
    r = read_record(path, quantity="acceleration", unit="g")
    assert r.fs_hz == 20480.0 and r.metadata["fs_variable"] == "fs"
    assert r.names == ("acc_x/acceleration", "acc_y/acceleration")
    np.testing.assert_allclose(r["acc_y/acceleration"], b * G, rtol=1e-15)
    assert r.metadata["mat_scalars"]["note"] == "bench run 3"
    assert r.metadata["mat_skipped"] == ["short"]
    assert r.metadata["mat_version"] == "5"


def test_v5_struct_in_the_mfpt_layout(tmp_path):
    gs = np.random.default_rng(9).normal(size=2000)
    path = tmp_path / "m.mat"
    scipy.io.savemat(path, {"bearing": {"gs": gs[:, None], "sr": 48828, "rate": 25, "load": "25"}})
    r = from_mat(path)
    assert r.metadata["mat_layout"] == "mfpt" and r.fs_hz == 48828.0 and r.speed_rpm == 1500.0
    assert r.metadata["load_lbs"] == 25.0 and r.names == ("bearing/acceleration",)
    np.testing.assert_allclose(r["bearing/acceleration"], gs * G, rtol=1e-15)
    cwru = tmp_path / "c.mat"
    scipy.io.savemat(cwru, {"X200_DE_time": gs[:, None], "X200RPM": 1772})
    r = from_mat(cwru, fs_hz=12000, unit="m/s^2")  # the caller knows better than the default g
    assert r.names == ("de/acceleration",) and r.speed_rpm == 1772.0
    np.testing.assert_array_equal(r["de/acceleration"], gs)


def test_v5_selection_names_and_fs_from_time(tmp_path):
    t = np.arange(1000) / 500.0
    path = tmp_path / "r.mat"
    scipy.io.savemat(path, {"t": t, "tq": 1e3 * np.ones(1000), "x": np.sin(t)})
    r = from_mat(path, variables={"tq": "generator/torque"}, unit="kN m")
    assert r.fs_hz == pytest.approx(500.0, rel=1e-12) and r.names == ("generator/torque",)
    assert r["generator/torque"][0] == 1e6
    with pytest.raises(InputError) as e:
        from_mat(path, variables=["nope"], quantity="torque")
    assert str(e.value).startswith("variables: must be signals of r.mat")
    with pytest.raises(InputError) as e:
        from_mat(path, variables=["x"])
    assert str(e.value).startswith("quantity: required for mat channel 'x'")


def test_fs_required_and_checked(tmp_path):
    path = tmp_path / "r.mat"
    scipy.io.savemat(path, {"x": np.zeros(10)})
    with pytest.raises(InputError) as e:
        from_mat(path, quantity="voltage")
    assert str(e.value).startswith("fs_hz: required for r.mat")
    scipy.io.savemat(path, {"x": np.zeros(10), "Fs": 100.0})
    with pytest.raises(InputError) as e:
        from_mat(path, quantity="voltage", fs_hz=200.0)
    assert str(e.value).startswith("fs_hz: must agree with the file's sample rate (100 Hz)")


def _write_v73(path, variables: dict):
    """A MATLAB v7.3 file as MATLAB writes it: HDF5 with a 512-byte header block, arrays
    stored transposed (an N x 1 column is a 1 x N dataset), MATLAB_class attributes."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as f:
        def put(group, name, value):
            if isinstance(value, dict):
                g = group.create_group(name)
                g.attrs["MATLAB_class"] = np.bytes_("struct")
                for k, v in value.items():
                    put(g, k, v)
            elif isinstance(value, str):
                ds = group.create_dataset(name, data=np.array([[ord(c)] for c in value], np.uint16).T)
                ds.attrs["MATLAB_class"] = np.bytes_("char")
            else:
                arr = np.atleast_2d(np.asarray(value, dtype=np.float64))
                ds = group.create_dataset(name, data=arr)
                ds.attrs["MATLAB_class"] = np.bytes_("double")
        for k, v in variables.items():
            put(f, k, v)
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM")


def test_v73_round_trip_with_struct(tmp_path):
    rng = np.random.default_rng(8)
    gs = rng.normal(size=3000)
    path = tmp_path / "r73.mat"
    _write_v73(path, {"bearing": {"gs": gs[None, :], "sr": 48828.0, "rate": 25.0, "load": "270"}})
    r = read_record(path)
    assert r.metadata["mat_version"] == "7.3" and r.metadata["mat_layout"] == "mfpt"
    assert r.fs_hz == 48828.0 and r.metadata["load_lbs"] == 270.0 and r.speed_rpm == 1500.0
    np.testing.assert_allclose(r["bearing/acceleration"], gs * G, rtol=1e-15)


def test_v73_generic(tmp_path):
    path = tmp_path / "g73.mat"
    x = np.linspace(0, 1, 50)
    _write_v73(path, {"torque": x[None, :], "sample_rate": 1000.0})
    r = from_mat(path, quantity="torque")
    assert r.fs_hz == 1000.0 and r.names == ("torque/torque",)
    np.testing.assert_array_equal(r["torque/torque"], x)


@pytest.mark.parametrize("keep", [0.05, 0.5, 0.95])
def test_truncated_files(tmp_path, keep):
    path = tmp_path / "r.mat"
    scipy.io.savemat(path, {"x": np.arange(5000.0), "fs": 10.0})
    data = path.read_bytes()
    bad = tmp_path / "bad.mat"
    bad.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(InputError) as e:
        from_mat(bad, quantity="voltage")
    assert str(e.value).startswith("path: must") and "\n" not in str(e.value)


def test_truncated_v73(tmp_path):
    path = tmp_path / "r73.mat"
    _write_v73(path, {"x": np.arange(5000.0)[None, :], "fs": 10.0})
    bad = tmp_path / "bad.mat"
    bad.write_bytes(path.read_bytes()[:3000])
    with pytest.raises(InputError) as e:
        from_mat(bad, quantity="voltage")
    assert str(e.value).startswith("path: must") and "\n" not in str(e.value)


def test_garbage(tmp_path):
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"\x00" * 300)
    with pytest.raises(InputError):
        from_mat(bad)


# ---- the real bearing records in ../shared (skipped when absent) ------------------------------

def _peak_hz(x, fs, lo, hi):
    n = 1 << int(np.ceil(np.log2(len(x)) + 2))  # zero-padded x4
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(len(x)), n))
    f = np.fft.rfftfreq(n, 1 / fs)
    band = (f >= lo) & (f <= hi)
    return f[band][np.argmax(spec[band])]


def test_cwru_records(shared_dir, tmp_path):
    folder = shared_dir / "datasets" / "real" / "cwru_bearing"
    path = folder / "12k_Drive_End_IR007_0_105.mat"
    with pytest.raises(InputError) as e:
        read_record(path)
    assert str(e.value).startswith("fs_hz: required") and "12000" in str(e.value)
    r = read_record(path, fs_hz=12000)
    raw = scipy.io.loadmat(path)
    assert r.names == ("de/acceleration", "fe/acceleration", "ba/acceleration")
    assert r.n_samples == 121265 and r.speed_rpm == 1797.0
    np.testing.assert_array_equal(r["de/acceleration"], raw["X105_DE_time"][:, 0] * G)
    assert r.metadata["source"] == "field" and r.metadata["cwru_record"] == 105
    assert "g assumed" in r.metadata["units_assumed"]["de/acceleration"]
    # the fs carried into the record puts the shaft line where the recorded speed says
    # (1797 rpm = 29.95 Hz; README: found at 29.94 Hz, peak/background 119)
    assert _peak_hz(r["de/acceleration"], r.fs_hz, 20, 40) == pytest.approx(1797 / 60, abs=0.1)

    saved = r.save(tmp_path / "cwru105.h5")  # the imported record survives its own format
    assert read_record(saved) == r

    normal = read_record(folder / "normal_0_97.mat", fs_hz=48000)
    assert normal.names == ("de/acceleration", "fe/acceleration") and normal.speed_rpm == 1796.0
    assert normal.duration_s == pytest.approx(243938 / 48000)


def test_mfpt_records(shared_dir):
    folder = shared_dir / "datasets" / "real" / "mfpt_bearing"
    loads = {"InnerRaceFault_vload_1.mat": 0.0, "OuterRaceFault_vload_1.mat": 25.0,
             "OuterRaceFault_vload_7.mat": 300.0}
    for name, load in loads.items():
        r = read_record(folder / name)
        raw = scipy.io.loadmat(folder / name, squeeze_me=True, struct_as_record=False)["bearing"]
        assert r.fs_hz == 48828.0 and r.n_samples == 146484
        assert r.names == ("bearing/acceleration",)
        assert r.metadata["load_lbs"] == load and r.speed_rpm == 1500.0  # 25 Hz nominal
        np.testing.assert_array_equal(r["bearing/acceleration"], raw.gs * G)
        assert r.metadata["mat_scalars"]["BPFO"] == 81.125
