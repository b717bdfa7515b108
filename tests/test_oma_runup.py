"""Run-up analysis on a synthetic run-up built without cmtools' simulator.

A shaft sweeps 600 -> 1500 rpm in 300 s (3 rpm/s) with a once-per-rev tacho; forces at orders
2, 3, 5 and 7 (amplitude ~ speed^2) drive two modes, 40 Hz (2 %) and 110 Hz (1.5 %), through
exact digital resonators (poles at exp(s/fs)). In-range crossings: 40 Hz with order 3 at
800 rpm and order 2 at 1200 rpm, 110 Hz with order 7 at 942.9 rpm and order 5 at 1320 rpm.
Order 9 is tracked but not excited: its 110 Hz crossing at 733.3 rpm must be reported
"not observed". The sweep is slow against the modes (df/dt <= 0.35 Hz/s, under
(zeta f)^2 = 0.64 and 2.7 Hz^2), so the order track is the steady-state |H| x force and the
peak sits within 1 % of f_n. The damping comes from a single-mode fit of the unsmoothed track
around its peak and is held to 5 %: the window (default 2.4 s Hann, ~1.2 s effective) against
the >= 9 s the line spends in a half-power band widens the peak by ~(1.2 / 9)^2 ~ 2 %
(the half-power width of the smoothed track, without the fit, was up to ~15 % wide).
"""

import types

import numpy as np
import pytest
import scipy.signal

from cmtools.oma import runup
from cmtools.records import Record

FS = 1000.0
T = 300.0
MODES = ((40.0, 0.02), (110.0, 0.015))
ORDERS = (2, 3, 5, 7)


def _record(seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(T * FS)) / FS
    rpm = 600 + 900 * t / T
    theta = 2 * np.pi * np.cumsum(rpm / 60.0) / FS       # rev angle of the shaft, rad
    force = sum((rpm / 1000) ** 2 * np.cos(k * theta + rng.uniform(0, 2 * np.pi))
                for k in ORDERS)
    y = np.zeros_like(t)
    for f, z in MODES:
        w = 2 * np.pi * f
        wd = w * np.sqrt(1 - z * z)
        a = np.exp(-z * w / FS)
        y += w ** 2 * scipy.signal.lfilter([0, a * np.sin(wd / FS) / wd / FS],
                                           [1, -2 * a * np.cos(wd / FS), a * a], force)
    y += 0.01 * y.std() * rng.normal(size=len(t))
    tacho = np.exp(-(((theta + np.pi) % (2 * np.pi) - np.pi) / 0.3) ** 2)   # smooth pulse
    return Record.from_arrays({"housing/acceleration/y": y, "shaft/pulse": tacho}, FS)


@pytest.fixture(scope="module")
def result():
    lines = [(f"order{k}", k / 60.0) for k in ORDERS + (9,)]
    model = types.SimpleNamespace(frequency_hz=np.array([f for f, _ in MODES]),
                                  rigid=np.array([False, False]))
    return runup(_record(), lines=lines, model=model)


@pytest.mark.parametrize("order,f_n,zeta", [(3, 40.0, 0.02), (2, 40.0, 0.02),
                                            (7, 110.0, 0.015), (5, 110.0, 0.015)])
def test_resonance_at_each_crossing(result, order, f_n, zeta):
    df = result.resonances()
    rows = df[df.excitation == f"order{order}"]
    speed = 60 * f_n / order
    hit = rows[(abs(rows.speed_rpm - speed) <= 0.02 * speed)]
    assert len(hit) == 1, df
    r = hit.iloc[0]
    assert abs(r.frequency_hz - f_n) / f_n <= 0.01
    assert abs(r.damping_ratio - zeta) / zeta <= 0.05
    assert r.model_mode == (1 if f_n == 40 else 2)


def test_unexcited_crossing_not_observed(result):
    df = result.to_frame()
    nob = df[df.label == "not observed"]
    assert list(nob.excitation) == ["order9"]
    assert nob.predicted_speed_rpm.iloc[0] == pytest.approx(60 * 110 / 9)
    # and no resonance invented elsewhere: every resonance is one of the two modes
    res = result.resonances()
    assert np.all(np.min(np.abs(res.frequency_hz.to_numpy()[:, None] - [40.0, 110.0]), axis=1)
                  <= 0.011 * res.frequency_hz.to_numpy())


def test_speed_from_tacho(result):
    assert result.speed_rpm.min() == pytest.approx(600, rel=0.01)
    assert result.speed_rpm.max() == pytest.approx(1500, rel=0.01)
