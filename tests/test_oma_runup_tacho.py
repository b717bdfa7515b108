"""Run-up speed from a slow (rotor) tacho, and a run-up analysed through it.

Closed forms: a constant-acceleration ramp ``n(t) = n0 + a t`` (rpm) puts the k-th once-per-rev
pulse at the root of ``(n0 t + a t^2 / 2) / 60 = k``. A rotor at 12 -> 20 rpm turns once in 5-3
s: the pulses are sparse, and any average over several of them (or a speed held flat before the
first one) is off by up to ``a x (averaging span)``, 0.05 rpm/s x 45 s ~ 19 % of the 0.25 rpm
between 12 and the first pulse -- here several percent of speed over the first 20 s. The speed
from the pulses must follow the closed form from the first pulse to the last, within the pulse-
time quantisation: one sample (1 / fs) in an interval of >= 3 s, 1.6e-4 at 2048 Hz, amplified at
most ~3x by the spline's derivative; tolerance 1e-3. A fast shaft (600 -> 1500 rpm, 25-40 ms
between pulses at 1 kHz) needs averaging over m pulses so that 1/fs over m intervals stays under
1e-3; tolerance 2e-3.

Run-up through the slow tacho: forces at orders 200 and 150 (amplitude ~ speed^2) drive one
mode, 45 Hz, 2 %, through an exact digital resonator; order 300 is tracked but not excited, so
its crossing of the model's (unexcited) 80 Hz mode at 16 rpm must be reported not observed.
Crossings: 45 x 60 / 200 = 13.5 rpm (30 s into the ramp: the half-power band spans 2 zeta n =
0.54 rpm, 11 s, and the speed is known only from the first pulse, 5 s in) and 45 x 60 / 150 = 18
rpm. The sweep through the mode, <= 0.17 Hz/s, is slow against (zeta f_n)^2 = 0.81 Hz^2/s, so
the order track is the steady-state response and its peak lies within 1 % of f_n and 2 % of the
crossing speed (issue 14's tolerances); the damping from the single-mode fit within 5 % (the
window's widening, ~(1.4 s / 10.6 s)^2 ~ 2 %). Costs about 2 s.
"""

import types

import numpy as np
import pytest
import scipy.signal

from cmtools.oma.runup import runup, tacho_speed
from cmtools.records import Record


def _ramp(n0, n1, T, fs, width=0.02):
    t = np.arange(int(T * fs)) / fs
    a = (n1 - n0) / T
    revs = (n0 * t + 0.5 * a * t * t) / 60.0
    pulse = ((revs % 1.0) < width).astype(float)       # 1 during the first 2 % of a turn
    return t, revs, pulse, a


def test_slow_tacho_speed_follows_the_ramp_from_first_to_last_pulse():
    fs = 2048.0
    t, revs, pulse, a = _ramp(12.0, 20.0, 160.0, fs)
    ts, v = tacho_speed(pulse, fs)
    first = np.flatnonzero(np.diff(np.floor(revs)) > 0)[0] / fs     # first pulse time, s
    assert ts[0] == pytest.approx(first, abs=2 / fs)
    assert ts[-1] > 160.0 - 3.1          # within one turn (3 s at 20 rpm) of the end
    err = np.abs(v - (12.0 + a * ts)) / (12.0 + a * ts)
    assert err.max() <= 1e-3, err.max()


def test_fast_tacho_speed_averages_over_enough_pulses():
    fs = 1000.0
    t, revs, pulse, a = _ramp(600.0, 1500.0, 60.0, fs, width=0.1)   # >= 4 samples
    ts, v = tacho_speed(pulse, fs)
    err = np.abs(v - (600.0 + a * ts)) / (600.0 + a * ts)
    assert err.max() <= 2e-3, err.max()


@pytest.fixture(scope="module")
def slow_runup():
    fs, T = 512.0, 160.0
    rng = np.random.default_rng(4)
    t, revs, pulse, a = _ramp(12.0, 20.0, T, fs)
    rpm = 12.0 + a * t
    force = sum((rpm / 20.0) ** 2 * np.cos(2 * np.pi * k * revs + rng.uniform(0, 2 * np.pi))
                for k in (200, 150))
    f_n, z = 45.0, 0.02
    w = 2 * np.pi * f_n
    wd = w * np.sqrt(1 - z * z)
    r = np.exp(-z * w / fs)
    y = w ** 2 * scipy.signal.lfilter([0, r * np.sin(wd / fs) / wd / fs],
                                      [1, -2 * r * np.cos(wd / fs), r * r], force)
    y += 0.01 * y.std() * rng.normal(size=len(t))
    rec = Record.from_arrays({"gearbox/acceleration/y": y, "rotor/pulse": pulse}, fs)
    model = types.SimpleNamespace(frequency_hz=np.array([f_n, 80.0]),
                                  rigid=np.array([False, False]))
    lines = [("order200", 200 / 60.0), ("order150", 150 / 60.0), ("order300", 300 / 60.0)]
    return runup(rec, lines=lines, model=model)


@pytest.mark.parametrize("name,speed", [("order200", 13.5), ("order150", 18.0)])
def test_slow_tacho_runup_finds_both_crossings(slow_runup, name, speed):
    df = slow_runup.resonances()
    hit = df[(df.excitation == name) & (abs(df.speed_rpm - speed) <= 0.02 * speed)
             & (abs(df.frequency_hz - 45.0) <= 0.01 * 45.0)]
    assert len(hit) == 1, df
    # single-mode fit of the unsmoothed track: the window (2.8 s Hann, ~1.4 s effective)
    # against the 10.6 s the line spends in the half-power band widens it by ~(1.4/10.6)^2
    assert hit.damping_ratio.iloc[0] == pytest.approx(0.02, rel=0.05)


def test_slow_tacho_runup_reports_the_unexcited_mode_not_observed(slow_runup):
    df = slow_runup.to_frame()
    nob = df[df.label == "not observed"]
    # order 300 is tracked but not excited: its 80 Hz crossing at 16 rpm is the only one
    # in range the record cannot show (80 Hz x order 200 / 150 at 24 / 32 rpm and 45 Hz x
    # order 300 at 9 rpm lie outside 12-20 rpm)
    assert list(nob.excitation) == ["order300"], nob
    assert nob.predicted_speed_rpm.iloc[0] == pytest.approx(16.0)
    assert slow_runup.speed_rpm.min() >= 12.0 and slow_runup.speed_rpm.max() <= 20.0
