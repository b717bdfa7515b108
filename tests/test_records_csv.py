"""CSV importer: headers with units, time column, fs asked for when absent, bad files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cmtools.errors import InputError
from cmtools.records import from_csv, read_record


def _write(path, text):
    path.write_text(text)
    return path


def test_round_trip_with_pandas_writer(tmp_path):
    rng = np.random.default_rng(3)
    n, fs = 2000, 5120.0
    a = rng.normal(size=n)
    tq = 1e3 + rng.normal(size=n)
    frame = pd.DataFrame({"time_s": np.arange(n) / fs, "hss/acceleration/y [g]": a,
                          "generator/torque [kN m]": tq, "rotor/speed": np.full(n, 16.1)})
    path = tmp_path / "r.csv"
    frame.to_csv(path, index=False, float_format="%.17g")
    r = read_record(path)
    assert r.fs_hz == pytest.approx(fs, rel=1e-12)
    assert r.names == ("hss/acceleration/y", "generator/torque", "rotor/speed")
    np.testing.assert_allclose(r["hss/acceleration/y"], a * 9.80665, rtol=1e-15)
    np.testing.assert_allclose(r["generator/torque"], tq * 1000.0, rtol=1e-15)
    assert r.channel("generator/torque").unit == "N m"
    assert r.metadata["unit_conversions"]["hss/acceleration/y"] == "g -> m/s^2 (x 9.80665)"
    assert "rotor/speed" in r.metadata["units_assumed"]


def test_fs_required_without_time_column(tmp_path):
    path = _write(tmp_path / "r.csv", "hss/acceleration/y,generator/torque\n1,2\n3,4\n")
    with pytest.raises(InputError) as e:
        from_csv(path)
    assert str(e.value).startswith("fs_hz: required for CSV without a time column")
    r = from_csv(path, fs_hz=100.0)
    assert r.n_samples == 2 and r["generator/torque"].tolist() == [2.0, 4.0]


def test_time_offset_moves_start_time_and_fs_is_checked(tmp_path):
    path = _write(tmp_path / "r.csv", "time [ms],a/voltage [mV]\n1000,1\n1001,2\n1002,3\n")
    r = from_csv(path, start_time="2024-01-01T00:00:00Z")
    assert r.fs_hz == pytest.approx(1000.0)
    assert r.start_time == "2024-01-01T00:00:01Z"
    assert r["a/voltage"].tolist() == pytest.approx([1e-3, 2e-3, 3e-3])
    with pytest.raises(InputError) as e:
        from_csv(path, fs_hz=2000.0)
    assert str(e.value).startswith("fs_hz: must agree with the time column")


def test_options_units_quantity_names(tmp_path):
    path = _write(tmp_path / "r.csv", "# exported by a DAQ\nDE,FE\n0.5,1\n-0.5,2\n")
    r = from_csv(path, fs_hz=12000.0, quantity="acceleration", units="g")
    assert r.names == ("de/acceleration", "fe/acceleration")
    assert r["de/acceleration"].tolist() == [0.5 * 9.80665, -0.5 * 9.80665]
    r = from_csv(path, fs_hz=1.0, names={"DE": "hss_de/acceleration/z"}, quantity={"FE": "voltage"})
    assert r.names == ("hss_de/acceleration/z", "fe/voltage")
    with pytest.raises(InputError) as e:
        from_csv(path, fs_hz=1.0)
    assert str(e.value).startswith("quantity: required for csv channel 'DE'")
    with pytest.raises(InputError) as e:
        from_csv(path, fs_hz=1.0, quantity="acceleration", units={"XX": "g"})
    assert str(e.value).startswith("units:")


def test_bad_cells_and_truncated_rows(tmp_path):
    path = _write(tmp_path / "r.csv", "time_s,a/torque\n0,1\n0.1,abc\n")
    with pytest.raises(InputError) as e:
        from_csv(path)
    assert str(e.value) == "a/torque: must be numbers in every row, got 'abc' in data row 2"
    path = _write(tmp_path / "t.csv", "time_s,a/torque,b/torque\n0,1,2\n0.1,3,4\n0.2,5")
    with pytest.raises(InputError) as e:
        from_csv(path)
    assert "b/torque: must be numbers in every row" in str(e.value) and "row 3" in str(e.value)


def test_non_uniform_time_and_wrong_unit(tmp_path):
    path = _write(tmp_path / "r.csv", "time_s,a/torque\n0,1\n0.1,2\n0.3,3\n")
    with pytest.raises(InputError) as e:
        from_csv(path)
    assert "uniformly sampled" in str(e.value)
    path = _write(tmp_path / "u.csv", "time_s,a/torque [m/s]\n0,1\n0.1,2\n")
    with pytest.raises(InputError) as e:
        from_csv(path)
    assert str(e.value).startswith("unit['a/torque [m/s]']: must be a unit of torque")


def test_empty_and_binary_files(tmp_path):
    with pytest.raises(InputError) as e:
        from_csv(_write(tmp_path / "e.csv", ""))
    assert str(e.value).startswith("path:")
    with pytest.raises(InputError) as e:
        from_csv(_write(tmp_path / "h.csv", "a/torque\n"), fs_hz=1.0)
    assert "at least one data row" in str(e.value)
    bad = tmp_path / "b.csv"
    bad.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(InputError) as e:
        from_csv(bad, fs_hz=1.0)
    assert "\n" not in str(e.value)


def test_record_to_csv_round_trip(tmp_path):
    from cmtools.records import Channel, Record

    rng = np.random.default_rng(4)
    r = Record([Channel("hss/acceleration/y", rng.normal(size=300)),
                Channel("rotor/speed", 16.0 + rng.normal(size=300))], 1000.0)
    path = r.to_csv(tmp_path / "r.csv")
    assert path.read_text().splitlines()[0] == "time_s,hss/acceleration/y [m/s^2],rotor/speed [rpm]"
    back = read_record(path)
    assert back.fs_hz == pytest.approx(1000.0, rel=1e-12) and back.names == r.names
    np.testing.assert_array_equal(back["hss/acceleration/y"], r["hss/acceleration/y"])
