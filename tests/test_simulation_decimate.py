"""Streaming zero-phase anti-alias decimation."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.simulation import StreamingDecimator
from cmtools.simulation._decimate import plan_stages
from cmtools.simulation._kernel import HAVE_NUMBA


def _run(dec, x, block):
    parts = [dec.process(x[i:i + block]) for i in range(0, len(x), block)]
    parts.append(dec.finish())
    return np.concatenate([p for p in parts if p.size])


def test_stage_plan_multiplies_to_factor():
    for f in (2, 7, 75, 80, 1000):
        assert np.prod(plan_stages(f)) == f


@pytest.mark.parametrize("engine", ["numpy"] + (["numba"] if HAVE_NUMBA else []))
def test_passband_flat_alias_rejected_zero_phase(engine):
    fs, R = 80000.0, 80
    t = np.arange(int(fs)) / fs
    f_pass, f_alias = 300.0, 1000.0 + 30.0     # 1030 Hz would alias to 30 Hz at 1 kHz
    x = np.stack([np.cos(2 * np.pi * f_pass * t), np.cos(2 * np.pi * f_alias * t)], axis=1)
    y = _run(StreamingDecimator(fs, R, engine=engine), x, 10007)
    assert y.shape == (1000, 2)
    to = np.arange(1000) / 1000.0
    inner = slice(100, -100)
    # pass band: same amplitude and phase (zero delay) to 1e-4
    np.testing.assert_allclose(y[inner, 0], np.cos(2 * np.pi * f_pass * to[inner]), atol=1e-4)
    # alias: attenuated by at least 95 dB (design 100 dB)
    assert np.max(np.abs(y[inner, 1])) < 10 ** (-95 / 20)


def test_block_size_does_not_change_result():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((50000, 3))
    a = _run(StreamingDecimator(50000.0, 50, engine="numpy"), x, 4096)
    b = _run(StreamingDecimator(50000.0, 50, engine="numpy"), x, 333)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    assert a.shape == (1000, 3)


def test_response_reports_passband_and_stopband():
    d = StreamingDecimator(80000.0, 80)
    assert d.passband_hz == pytest.approx(400.0)
    r = d.response([100.0, 400.0, 500.0, 2000.0])
    assert abs(r[0] - 1) < 1e-4 and abs(r[1] - 1) < 1e-4
    assert r[2] < 1e-4 and r[3] < 1e-4
