"""Order tracking: a linear run-up becomes a single order line, for every speed source."""

import numpy as np
import pytest

from cmtools.analysis import (SpeedProfile, amplitude_spectrum, find_peaks, order_spectrum,
                              speed_from_signal, speed_from_tacho)

FS = 5000.0
T = 10.0
RPM0, RPM1 = 600.0, 1200.0
ORDER = 12.0


def run_up(noise=0.05, seed=0):
    n = int(FS * T)
    t = np.arange(n) / FS
    theta = RPM0 / 60 * t + 0.5 * (RPM1 - RPM0) / 60 / T * t ** 2   # revolutions
    x = np.sin(2 * np.pi * ORDER * theta) + 0.3 * np.sin(2 * np.pi * 2 * theta)
    x = x + noise * np.random.default_rng(seed).standard_normal(n)
    phase = np.mod(theta + 0.5, 1.0) - 0.5
    tacho = 5.0 * np.exp(-(phase / 0.05) ** 2)   # one analog pulse per revolution
    return t, x, tacho


def concentration(spec, centre, half_width):
    m = np.abs(spec.frequency_hz - centre) <= half_width
    p = spec.values ** 2
    return p[m].sum() / p[(spec.frequency_hz > centre / 2)].sum()


@pytest.mark.parametrize("source", ["speed", "profile", "tacho", "tracked"])
def test_chirp_becomes_a_single_order_line(source):
    t, x, tacho = run_up()
    kw = {"speed": {"speed_rpm": RPM0 + (RPM1 - RPM0) * t / T},
          "profile": {"speed_rpm": SpeedProfile(np.array([0.0, T]), np.array([RPM0, RPM1]))},
          "tacho": {"tacho": tacho},
          "tracked": {"track": {"order": ORDER, "speed_range_rpm": (500.0, 1300.0)}}}[source]
    o = order_spectrum(x, FS, **kw)
    pk = find_peaks(o.spectrum)
    assert len(pk) == 2                                   # orders 12 and 2, nothing else
    i = pk.nearest(ORDER, 0.5)
    assert abs(pk.frequency_hz[i] - ORDER) < 0.1 * o.resolution_orders
    assert pk.amplitude[i] == pytest.approx(1.0, rel=0.01)
    j = pk.nearest(2.0, 0.5)
    assert pk.amplitude[j] == pytest.approx(0.3, rel=0.01)
    assert concentration(o.spectrum, ORDER, 6 * o.resolution_orders) > 0.99
    assert o.resolution_orders == pytest.approx(1 / 150.0, rel=0.02)   # 150 revolutions
    # the plain FFT smears the same line over 120-240 Hz
    s = amplitude_spectrum(x, FS)
    assert s.values.max() < 0.2
    assert concentration(s, 180.0, 6 * s.resolution_hz) < 0.1


def test_speed_estimates_follow_the_true_run_up():
    t, x, tacho = run_up()
    true = lambda tt: RPM0 + (RPM1 - RPM0) * tt / T  # noqa: E731
    tp = speed_from_tacho(tacho, FS)
    np.testing.assert_allclose(tp.speed_rpm, true(tp.time_s), rtol=1e-3)
    tr = speed_from_signal(x, FS, order=ORDER, speed_range_rpm=(500.0, 1300.0))
    inner = (tr.time_s > 0.5) & (tr.time_s < T - 0.5)
    np.testing.assert_allclose(tr.speed_rpm[inner], true(tr.time_s[inner]), rtol=3e-3)


def test_order_results_tables_and_plots():
    import matplotlib

    matplotlib.use("Agg")
    t, x, tacho = run_up()
    o = order_spectrum(x, FS, tacho=tacho, max_order=50)
    assert o.order[-1] <= 50
    assert list(o.to_frame().columns) == ["order", "amplitude"]
    assert "order" in o.plot().get_xlabel()
    assert "rpm" in o.speed.plot().get_ylabel()
    assert "rev" in o.angle_signal.plot().get_xlabel()
