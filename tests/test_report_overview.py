"""First screen as data: velocity RMS against closed forms, warnings with controls, the
strongest lines of each channel."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.analysis.units import integrate_to_velocity
from cmtools.batch._synthetic import TONES, synthetic_record
from cmtools.indicators import band_rms
from cmtools.records import Channel, Record
from cmtools.report import build_report
from cmtools.report._overview import VELOCITY_BAND_HZ

FS = 2048.0


def test_first_screen_velocity_rms_is_the_indicators_band_rms_and_the_closed_form():
    # tones on the 0.125 Hz bins of 8 s (whole periods): Parseval over the band is exact;
    # 5 Hz lies outside 10-1000 Hz and must not count
    t = np.arange(int(8 * FS)) / FS
    x = 3.0 * np.sin(2 * np.pi * 120.25 * t) + 0.5 * np.sin(2 * np.pi * 5.0 * t) \
        + 1.0 * np.sin(2 * np.pi * 640.75 * t + 0.4)
    rec = Record([Channel("gearbox/acceleration/y", x, "acceleration", "m/s^2")], FS,
                 metadata={"speed_rpm": 18.0})
    rep = build_report(rec, "srikanth2016", campbell=None)
    v = rep.overview.iloc[0]["velocity_rms_mm_s"]
    exact = 1e3 * np.sqrt(0.5 * (3.0 / (2 * np.pi * 120.25)) ** 2
                          + 0.5 * (1.0 / (2 * np.pi * 640.75)) ** 2)
    assert v == pytest.approx(exact, rel=1e-9)
    # one implementation: the report's number is the indicators' (same call, same transform)
    assert v == band_rms(x, FS, VELOCITY_BAND_HZ, quantity="velocity")


@pytest.fixture(scope="module")
def record():
    return synthetic_record(18.0, duration_s=8.0, fs_hz=FS, noise=0.02, seed=3)


def _codes(rep):
    return {w["code"] for w in rep.warnings}


def test_a_steady_long_enough_record_of_the_right_drivetrain_has_no_warning():
    # 36 s at 18 rpm: 10.8 rotor revolutions, over identify's short-record threshold of 10
    record = synthetic_record(18.0, duration_s=36.0, fs_hz=1024.0, noise=0.02, seed=3)
    rep = build_report(record, "srikanth2016", campbell=None)
    assert _codes(rep) == set()
    ov = rep.overview
    assert list(ov["channel"]) == ["gearbox/acceleration/y"]   # internal torque not listed
    row = ov.iloc[0]
    assert [ln["name"] for ln in row["lines"]] == [n for n, _ in sorted(
        TONES, key=lambda nt: -nt[1])][:5]
    amps = [ln["amplitude"] for ln in row["lines"]]
    np.testing.assert_allclose(amps, sorted([a for _, a in TONES], reverse=True)[:5], rtol=0.01)
    assert row["unit"] == "m/s^2"
    # the overall velocity equals the RMS of the integrated signal: 36864 samples is a fast
    # FFT length (no padding), so Parseval makes the two equal to rounding (the 512 Hz
    # Nyquist bin, whose imaginary part irfft drops, holds 2e-10 of the band's power)
    v = integrate_to_velocity(record["gearbox/acceleration/y"], record.fs_hz, f_min_hz=10.0,
                              f_max_hz=1000.0)
    assert row["velocity_rms_mm_s"] == pytest.approx(float(np.sqrt(np.mean(v ** 2))), rel=1e-9)
    # the channel's component (gearbox, from its name) gives the VDI 3834 zone of that value:
    # gearbox velocity 10-1000 Hz, B/C 3.5 mm/s, C/D 5.6 mm/s, a boundary value in the upper zone
    vr = row["velocity_rms_mm_s"]
    assert row["zone"] == ("A/B" if vr < 3.5 else "C" if vr < 5.6 else "D")


def test_warnings_speed_varies_mismatch_short_record_channels_left_out(record):
    n = record.n_samples
    t = record.time_s()
    vib = record.channel("gearbox/acceleration/y")
    speed = Channel("rotor/speed", 18.0 * (1 + 0.08 * np.sin(2 * np.pi * 0.25 * t)), "speed",
                    "rpm")
    second = Channel("gearbox/acceleration/z", vib.data[::-1].copy(), "acceleration", "m/s^2")
    rec = Record([vib, second, speed], record.fs_hz,
                 metadata={"speed_rpm": 18.0, "drivetrain": "nrel5mw"})
    rep = build_report(rec, "srikanth2016", campbell=None, max_channels=1)
    assert _codes(rep) == {"speed_varies", "drivetrain_mismatch", "short_record",
                           "channels_left_out"}
    # identify's (the order domain used) and the record's own (the speed channel's spread)
    assert any("order domain" in w["message"] for w in rep.warnings if w["code"] == "speed_varies")
    sv = next(w for w in rep.warnings if w["code"] == "speed_varies" and "std/mean" in w["message"])
    # std/mean of 1 + 0.08 sin over whole periods (2 in 8 s) = 0.08 / sqrt(2) = 5.7 %
    assert "5.7 %" in sv["message"]
    assert rep.speed_spread["spread"] == pytest.approx(0.08 / np.sqrt(2), rel=0.01)
    # 8 s at 18 rpm is 2.4 revolutions of the rotor, the slowest shaft (identify's warning)
    assert "2.4 revolutions" in next(w["message"] for w in rep.warnings
                                     if w["code"] == "short_record")
    # analysed in the order domain, the channel still has its 10-1000 Hz velocity RMS, read
    # from its samples
    row = rep.overview.set_index("channel").loc["gearbox/acceleration/y"]
    assert row["velocity_rms_mm_s"] == band_rms(vib.data, record.fs_hz, VELOCITY_BAND_HZ,
                                                quantity="velocity")
    del n
