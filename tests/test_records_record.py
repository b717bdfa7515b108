"""Channel and Record: validation (one-line errors naming the field), access, tables, figures."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from cmtools.errors import InputError
from cmtools.records import QUANTITIES, Channel, Record, check_channel_name, quantity_for_unit, to_si


def _rec(n=1000, fs=1000.0, **kw):
    t = np.arange(n) / fs
    return Record([Channel("hss/acceleration/y", np.sin(2 * np.pi * 50 * t), "acceleration", "m/s^2"),
                   Channel("rotor/speed", np.full(n, 16.5), "speed", "rpm")], fs, **kw)


def _one_line(exc_info, *words):
    msg = str(exc_info.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg
    return msg


# ---- channel names, quantities, units ------------------------------------------------------

@pytest.mark.parametrize("name", ["gear3/angular_acceleration", "gear3/acceleration/y",
                                  "generator/torque", "stage2.mesh/internal_torque", "rotor/speed",
                                  "HSS_DE/acceleration/-x", "node12/displacement/rz"])
def test_valid_names(name):
    comp, q, axis = check_channel_name(name)
    assert q in QUANTITIES and name.startswith(comp)


@pytest.mark.parametrize("name", ["gear3", "gear3/", "/acceleration", "gear 3/acceleration",
                                  "gear3/acceleration/y/z", "gear3/accel", "gear3/Acceleration", 3])
def test_bad_names(name):
    with pytest.raises(InputError) as e:
        Channel(name, [1.0, 2.0], "acceleration", "m/s^2")
    _one_line(e, "name:")


def test_quantity_must_match_name_and_be_known():
    with pytest.raises(InputError) as e:
        Channel("gear3/acceleration", [1.0], "torque", "N m")
    _one_line(e, "gear3/acceleration.quantity", "'torque'")
    with pytest.raises(InputError) as e:
        Channel("gear3/acceleration", [1.0], "jerk", "m/s^3")
    _one_line(e, "quantity", "'jerk'")


def test_unit_must_be_the_si_unit():
    assert Channel("gear3/acceleration", [1.0], "acceleration", "m/s2").unit == "m/s^2"
    assert Channel("rotor/torque", [1.0], "torque", "Nm").unit == "N m"
    assert Channel("rotor/torque", [1.0]).unit == "N m"  # default: the SI unit
    with pytest.raises(InputError) as e:
        Channel("gear3/acceleration", [1.0], "acceleration", "g")
    _one_line(e, "gear3/acceleration.unit", "'m/s^2'", "to_si", "'g'")
    with pytest.raises(InputError) as e:
        Channel("gear3/acceleration", [1.0], "acceleration", "furlong")
    _one_line(e, "unit", "'furlong'")


def test_every_quantity_has_its_si_unit_in_the_conversion_table():
    for q, unit in QUANTITIES.items():
        values, note = to_si([2.0], unit, q)
        assert values[0] == 2.0 and note is None


@pytest.mark.parametrize("value, unit, quantity, expected", [
    (1.0, "g", "acceleration", 9.80665),                 # standard gravity, exact by definition
    (1.0, "mm/s", "velocity", 1e-3),
    (25.4, "um", "displacement", 25.4e-6),
    (1.0, "in/s", "velocity", 0.0254),
    (2.0, "kNm", "torque", 2000.0),
    (1.0, "lbf ft", "torque", 1.3558179483314004),       # NIST SP 811
    (60.0, "rpm", "angular_velocity", 2 * math.pi),
    (2 * math.pi, "rad/s", "speed", 60.0),
    (180.0, "deg", "angle", math.pi),
    (20.0, "degC", "temperature", 293.15),
    (32.0, "degF", "temperature", 273.15),
    (1.0, "bar", "pressure", 1e5),
    (1.0, "m s^-2", "acceleration", 1.0),
])
def test_unit_conversions(value, unit, quantity, expected):
    out, _ = to_si([value], unit, quantity)
    assert out[0] == pytest.approx(expected, rel=1e-12)


def test_quantity_for_unit():
    assert quantity_for_unit("g") == "acceleration"
    assert quantity_for_unit("N.m") == "torque"
    assert quantity_for_unit("rpm") == "speed"
    assert quantity_for_unit("V") == "voltage"
    assert quantity_for_unit("") is None


@pytest.mark.parametrize("data, word", [
    (np.zeros((3, 2)), "1-D"), ([], "at least one"), ([1.0, np.nan], "finite"),
    ([1.0, np.inf], "finite"), (np.array([1 + 1j]), "real"), (["a", "b"], "numbers"),
])
def test_bad_data(data, word):
    with pytest.raises(InputError) as e:
        Channel("gear3/acceleration", data)
    _one_line(e, "gear3/acceleration.data", word)


def test_data_is_read_only_float64_view():
    src = np.arange(5, dtype=np.float64)
    ch = Channel("gear3/acceleration", src)
    assert ch.data.dtype == np.float64 and np.shares_memory(ch.data, src)
    with pytest.raises(ValueError):
        ch.data[0] = 1.0
    src[0] = 7.0  # the caller's array stays writeable
    assert Channel("gear3/acceleration", np.arange(3, dtype=np.float32)).data.dtype == np.float64
    assert Channel("gear3/acceleration", np.array([1, 2], dtype=np.int16)).data.tolist() == [1.0, 2.0]


def test_sum_overflow_is_not_mistaken_for_nan():
    ch = Channel("gear3/acceleration", [1e308, 1e308])
    assert ch.data[0] == 1e308


# ---- record validation ---------------------------------------------------------------------

def test_unequal_lengths():
    with pytest.raises(InputError) as e:
        Record([Channel("a/torque", [1.0, 2.0]), Channel("b/torque", [1.0])], 10.0)
    _one_line(e, "channels", "same length", "'b/torque'")


@pytest.mark.parametrize("fs", [float("nan"), 0.0, -1.0, float("inf"), "1000", True, None])
def test_bad_fs(fs):
    with pytest.raises(InputError) as e:
        Record([Channel("a/torque", [1.0])], fs)
    _one_line(e, "fs_hz:")


def test_duplicate_names_and_empty():
    with pytest.raises(InputError) as e:
        Record([Channel("a/torque", [1.0]), Channel("a/torque", [2.0])], 1.0)
    _one_line(e, "channels[1].name", "unique")
    with pytest.raises(InputError) as e:
        Record([], 1.0)
    _one_line(e, "channels")
    with pytest.raises(InputError) as e:
        Record([np.zeros(3)], 1.0)
    _one_line(e, "channels[0]", "Channel")


@pytest.mark.parametrize("value, expected", [
    ("2024-05-01T12:00:00Z", "2024-05-01T12:00:00Z"),
    ("2024-05-01T14:00:00+02:00", "2024-05-01T12:00:00Z"),
    ("2024-05-01T12:00:00.250000Z", "2024-05-01T12:00:00.250000Z"),
    ("2024-05-01 12:00:00.5-01:00", "2024-05-01T13:00:00.500000Z"),
    (np.datetime64("2024-05-01T12:00:00.000001"), "2024-05-01T12:00:00.000001Z"),
])
def test_start_time_normalised(value, expected):
    assert _rec(start_time=value).start_time == expected


@pytest.mark.parametrize("value", ["2024-05-01T12:00:00", "2024-05-01", "yesterday", 1714564800])
def test_bad_start_time(value):
    with pytest.raises(InputError) as e:
        _rec(start_time=value)
    _one_line(e, "start_time:")


def test_metadata_checked_and_normalised():
    r = _rec(metadata={"speed_rpm": np.float64(1790.0), "source": "simulated",
                       "simulation": {"dt_s": 5e-5, "seeds": (1, 2)}, "n": np.int64(3)})
    assert r.metadata == {"speed_rpm": 1790.0, "source": "simulated",
                          "simulation": {"dt_s": 5e-5, "seeds": [1, 2]}, "n": 3}
    assert r.speed_rpm == 1790.0
    for meta, field in [({"source": "lab"}, "metadata.source"), ({"speed_rpm": -5}, "metadata.speed_rpm"),
                        ({"x": {"y": object()}}, "metadata.x.y"), ({"x": float("nan")}, "metadata.x"),
                        ([1], "metadata"), ({"drivetrain": 3}, "metadata.drivetrain")]:
        with pytest.raises(InputError) as e:
            _rec(metadata=meta)
        _one_line(e, field)


def test_ground_truth():
    gt = pd.DataFrame({"name": ["stage1.mesh", "stage3.mesh"], "kind": ["mesh", "mesh"],
                       "frequency_hz": [25.2, 700.0], "amplitude": [1.0, 0.5]}, index=[5, 9])
    r = _rec(ground_truth=gt)  # fs 1000 Hz: Nyquist 500 Hz
    assert r.ground_truth["below_nyquist"].tolist() == [True, False]
    assert list(r.ground_truth.index) == [0, 1] and "amplitude" in r.ground_truth
    with pytest.raises(InputError) as e:
        _rec(ground_truth=gt.drop(columns="kind"))
    _one_line(e, "ground_truth", "kind")
    with pytest.raises(InputError) as e:
        _rec(ground_truth={"name": []})
    _one_line(e, "ground_truth")


# ---- access --------------------------------------------------------------------------------

def test_access():
    r = _rec(n=2000, fs=1000.0)
    assert r.names == ("hss/acceleration/y", "rotor/speed")
    assert r.n_samples == 2000 and r.duration_s == 2.0
    assert r.time_s()[1] == 1e-3 and r.time_s()[-1] == pytest.approx(1.999, abs=1e-15)
    assert r.channel("rotor/speed").unit == "rpm"
    assert r["rotor/speed"][0] == 16.5 and "rotor/speed" in r and len(r) == 2
    with pytest.raises(InputError) as e:
        r.channel("rotor/torque")
    _one_line(e, "channel:", "hss/acceleration/y", "rotor/speed", "'rotor/torque'")


def test_select_and_segment():
    r = _rec(n=1000, fs=100.0, start_time="2024-01-01T00:00:00Z", metadata={"speed_rpm": 10})
    s = r.select(["rotor/speed"])
    assert s.names == ("rotor/speed",) and s.metadata == r.metadata
    seg = r.segment(2.0, 3.5)
    assert seg.n_samples == 150 and seg.start_time == "2024-01-01T00:00:02Z"
    np.testing.assert_array_equal(seg["hss/acceleration/y"], r["hss/acceleration/y"][200:350])
    with pytest.raises(InputError):
        r.segment(20.0)


def test_from_arrays_converts_and_notes():
    r = Record.from_arrays({"hss/acceleration/x": [1.0, 2.0], "generator/torque": [3.0, 4.0]}, 10.0,
                           units={"hss/acceleration/x": "g"}, metadata={"source": "field"})
    assert r["hss/acceleration/x"].tolist() == [9.80665, 2 * 9.80665]
    assert r.metadata["unit_conversions"] == {"hss/acceleration/x": "g -> m/s^2 (x 9.80665)"}
    with pytest.raises(InputError):
        Record.from_arrays({"a/torque": [1.0]}, 1.0, units={"b/torque": "kNm"})


def test_to_frame_and_summary():
    r = _rec(n=1000, fs=1000.0)
    f = r.to_frame()
    assert f.index.name == "time_s" and list(f.columns) == list(r.names)
    assert f.attrs["units"]["rotor/speed"] == "rpm"
    s = r.summary().set_index("name")
    assert s.loc["hss/acceleration/y", "rms"] == pytest.approx(1 / math.sqrt(2), rel=1e-12)  # 50 whole periods


def test_repr_and_equality():
    r = _rec(metadata={"source": "simulated"})
    text = repr(r)
    assert "2 channels x 1000 samples" in text and "rotor/speed" in text and "[rpm]" in text
    assert r == _rec(metadata={"source": "simulated"})
    assert r != _rec(metadata={"source": "field"})
    assert r != _rec(fs=999.0)


def test_plot_one_axes_per_unit():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = _rec(n=100000, fs=10000.0)
    axes = r.plot()
    assert len(axes) == 2
    assert axes[0].get_ylabel() == "acceleration [m/s^2]" and axes[1].get_ylabel() == "speed [rpm]"
    assert "time" in axes[-1].get_xlabel() and "[s]" in axes[-1].get_xlabel()
    line = axes[0].get_lines()[0]
    assert len(line.get_ydata()) <= 20001
    assert max(line.get_ydata()) == pytest.approx(r["hss/acceleration/y"].max())  # peaks kept
    with pytest.raises(InputError) as e:
        fig, ax = plt.subplots()
        r.plot(ax)
    _one_line(e, "ax:", "2 axes")
    plt.close("all")


def test_pickle_round_trip_keeps_data_read_only():
    import pickle

    r = _rec(metadata={"source": "field"})
    back = pickle.loads(pickle.dumps(r))
    assert back == r and not back.channel("rotor/speed").data.flags.writeable
