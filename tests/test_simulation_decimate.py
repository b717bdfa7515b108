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


@pytest.mark.parametrize("engine", ["numpy"] + (["numba"] if HAVE_NUMBA else []))
def test_half_band_stage_equals_the_unrounded_design(engine):
    # 102.4 kHz -> 25.6 kHz: the first stage (cut at a quarter of its input rate) is a
    # half-band filter whose every second tap the design gives as ~1e-17 and the decimator
    # sets to exactly 0 (the FIR loops skip them). Against the full-precision taps applied
    # by np.convolve (centred, edge padding), stage by stage: equal to 1e-14 of the signal
    from scipy import signal as sg

    fs, R = 102400.0, 4
    d = StreamingDecimator(fs, R, engine=engine)
    h1 = d.stages[0].h
    kh = (len(h1) - 1) // 2
    assert np.all(h1[kh + 2::2] == 0.0) and np.all(h1[kh + 1::2] != 0.0)
    x = np.random.default_rng(3).standard_normal((20000, 2))
    y = _run(d, x, 4099)
    ref = x
    fsi = fs
    for st in d.stages:
        # the same design as the decimator's, without zeroing
        f_last = st is d.stages[-1]
        f_pass = d.passband_hz if f_last else 0.5 * d.fs_out_hz
        f_stop = 0.5 * d.fs_out_hz if f_last else fsi / st.r - 0.5 * d.fs_out_hz
        n, beta = sg.kaiserord(100.0, (f_stop - f_pass) / (0.5 * fsi))
        n = n + 1 if n % 2 == 0 else n
        h = sg.firwin(n, 0.5 * (f_pass + f_stop), window=("kaiser", beta), fs=fsi)
        assert len(h) == len(st.h) and np.abs(h - st.h).max() <= 1e-16
        k = (len(h) - 1) // 2
        pad = np.concatenate([np.repeat(ref[:1], k, 0), ref, np.repeat(ref[-1:], k, 0)])
        full = np.stack([np.convolve(pad[:, c], h, mode="valid") for c in range(2)], 1)
        ref = full[::st.r]
        fsi /= st.r
    assert y.shape == ref.shape == (5000, 2)
    assert np.abs(y - ref).max() <= 1e-14 * np.abs(ref).max()
