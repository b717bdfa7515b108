"""identify with a varying speed: +-3 % with a speed channel (analysed in the order domain,
warning speed_varies), run-ups with a tacho and without (tracking quality, warning
speed_tracking_poor). Signals built here from a speed profile: phase = order x angle."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.analysis.identify import identify
from cmtools.drivetrain import load_drivetrain
from cmtools.kinematics import frequency_table
from cmtools.records import Channel, Record

FS = 5000.0
SECONDS = 20.0
RPM = 1790.0                                   # zhang2017-2mw reference shaft (shaft3)
LINES = {"shaft3.1x": 0.3, "stage2.mesh.1x": 1.0, "stage2.mesh.2x": 0.4, "stage3.mesh.1x": 0.6}


def _orders():
    t = frequency_table(load_drivetrain("zhang2017-2mw"), RPM).set_index("name")["frequency_hz"]
    return {n: t[n] / (RPM / 60.0) for n in LINES}


def _signal(rpm_t, extra_tone_hz=None, extra_amp=0.0, seed=0):
    rng = np.random.default_rng(seed)
    n = rpm_t.size
    rev = np.cumsum(rpm_t / 60.0) / FS                       # revolutions of shaft3
    x = 0.01 * rng.standard_normal(n)
    for k, (name, order) in enumerate(_orders().items()):
        x += LINES[name] * np.sin(2 * np.pi * order * rev + k)
    if extra_tone_hz is not None:
        x += extra_amp * np.sin(2 * np.pi * extra_tone_hz * np.arange(n) / FS)
    return x, rev


def _check_lines(res):
    m = res.matched.set_index("match")
    for name, a in LINES.items():
        assert name in m.index, f"{name} not found; {sorted(m.index)}"
        assert m.loc[name, "amplitude"] == pytest.approx(a, rel=0.05), name


def test_speed_varying_3_percent_with_a_speed_channel_goes_to_the_order_domain():
    t = np.arange(int(FS * SECONDS)) / FS
    rpm_t = RPM * (1 + 0.03 * np.sin(2 * np.pi * t / 10.0))
    x, _ = _signal(rpm_t)
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2"),
                  Channel("shaft3/speed", rpm_t, "speed", "rpm")], FS)
    res = identify(rec, "zhang2017-2mw", channel="hss/acceleration/y")
    assert "speed_varies" in [w["code"] for w in res.warnings]
    assert res.method == "order" and res.details["speed_source"] == "channel shaft3/speed"
    assert res.speed_rpm == pytest.approx(RPM, rel=1e-3)
    _check_lines(res)


def _run_up():
    t = np.arange(int(FS * SECONDS)) / FS
    return 1500.0 + 300.0 * t / SECONDS                     # 1500 -> 1800 rpm


def test_run_up_with_a_tacho():
    rpm_t = _run_up()
    x, rev = _signal(rpm_t)
    pulse = ((rev % 1.0) < 0.25).astype(float)          # one pulse per rev, 25 % duty
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2"),
                  Channel("shaft3/pulse", pulse, "pulse", "1")], FS)
    res = identify(rec, "zhang2017-2mw", channel="hss/acceleration/y", method="order",
                   speed_rpm=1650.0)
    assert res.details["speed_source"] == "tacho channel shaft3/pulse"
    _check_lines(res)


def test_run_up_without_a_tacho_is_tracked_on_its_dominant_mesh_line():
    x, _ = _signal(_run_up())
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], FS)
    res = identify(rec, "zhang2017-2mw", method="order", speed_rpm=1650.0, speed_tolerance=0.05)
    assert res.details["speed_source"].startswith("tracked line stage2.mesh.1x")
    assert res.details["speed_tracking_quality"] >= 0.8
    assert not any(w["code"] == "speed_tracking_poor" for w in res.warnings)
    _check_lines(res)


def test_two_lines_of_similar_level_crossing_are_tracked_or_warned():
    """A fixed 137 Hz tone as strong as the stage-2 mesh, which sweeps through it
    (125.0 -> 150.0 Hz): the tracker either follows the mesh (every order line found) or
    says its tracking is poor."""
    x, _ = _signal(_run_up(), extra_tone_hz=137.0, extra_amp=1.0)
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], FS)
    res = identify(rec, "zhang2017-2mw", method="order", speed_rpm=1650.0, speed_tolerance=0.05)
    poor = any(w["code"] == "speed_tracking_poor" for w in res.warnings)
    print(res.details.get("speed_tracking_quality"), poor)
    if not poor:
        _check_lines(res)
