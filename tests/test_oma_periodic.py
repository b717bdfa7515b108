"""Removal of synchronous (shaft-periodic) components before OMA: closed-form checks.

The record: four broadband-driven modes (tests/_oma_synth.py; one mode exactly on the 20th
harmonic of shaft 1) plus two "per-tooth" combs, each exactly periodic in one shaft's
revolution (1.37 Hz: 365 samples and a fraction per revolution at 500 Hz, so the phase bins
are filled unevenly; 0.4137 Hz), built as Fourier series with the ``sinc^2(k / Z)``
envelope of tooth-to-tooth deviations (Z = 23 and 61 teeth) and every harmonic below
0.4 fs, together 3 times the modes' RMS (lines 30-50 dB over the modal floor, as on the
simulator's records).

Tolerances. A band-limited periodic signal is removed up to the interpolation of the
8-times finer table (attenuation ``sinc^2(f / (8 f_bin))``: 0.8 % at 0.4 fs, the top
harmonic) and the uneven filling of the bins, so its residual is under 1 % of its RMS. On
white noise a synchronous average over ``M`` periods has variance ``sigma^2 / M`` per bin;
the bin-width deconvolution raises that by the mean of ``1 / sinc^2(k / nb)`` over the kept
harmonics (1.38 for ``k / nb`` up to 0.5), so the removed share of a white record is
``sum 1.38 / M_i`` in expectation (standard deviation ~ ``sqrt(2 / nb)`` of itself, 7 %
here): the test allows 25 % around it. An estimator whose bins hold ``M / 4`` samples (the
previous one) removes four times as much and fails. Control: without the removal SSI
misses or shifts a mode. Modes: 0.5 % in frequency, 20 % in
damping (the issue's, above 10 Hz; test_oma_ssi explains the standard deviations).
Cost: about 4 s.
"""

import numpy as np
import pytest

from _oma_synth import response, structure
from cmtools.oma import ssi_cov
from cmtools.oma._periodic import remove_periodic

FS, T = 500.0, 120.0
SHAFTS = ((1.37, 23), (0.4137, 61))          # (revolution frequency Hz, teeth)
F = np.array([12.0, 20 * 1.37, 61.3, 95.0])
Z = np.array([0.02, 0.01, 0.015, 0.01])


def _comb(n, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    out = np.zeros(n)
    for fr, teeth in SHAFTS:
        k = np.arange(1, int(0.4 * FS / fr) + 1)
        amp = np.sinc(k / teeth) ** 2 * rng.normal(size=k.size)
        ph = rng.uniform(0, 2 * np.pi, size=k.size)
        out += (amp[:, None] * np.cos(2 * np.pi * fr * k[:, None] * t + ph[:, None])).sum(0)
    return out


@pytest.fixture(scope="module")
def data():
    phi = structure(F, Z, 4, 31)
    modes = response(F, Z, phi, FS, T, 31, noise=0.0)
    n = modes.shape[1]
    comb = np.stack([_comb(n, 100 + c) for c in range(4)])
    comb *= 3 * modes.std(axis=1, keepdims=True) / comb.std(axis=1, keepdims=True)
    return modes, comb


PERIODS = [1 / fr for fr, _ in SHAFTS]


def test_a_periodic_comb_is_removed(data):
    _, comb = data
    clean, used = remove_periodic(comb, FS, PERIODS)
    assert used == PERIODS
    assert np.all(clean.std(axis=1) / comb.std(axis=1) < 0.01)


def test_white_noise_loses_only_the_synchronous_share():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(2, int(T * FS)))
    clean, _ = remove_periodic(x, FS, PERIODS)
    removed = np.mean((x - clean) ** 2) / np.mean(x ** 2)
    M = np.array([T / p for p in PERIODS])
    h = np.linspace(0, 0.5, 2001)[1:]
    expected = np.mean(1 / np.sinc(h) ** 2) * np.sum(1 / M)
    assert abs(removed / expected - 1) < 0.25, (removed, expected)


def test_modes_stay_after_the_removal(data):
    modes, comb = data
    y = modes + comb
    clean, _ = remove_periodic(y, FS, PERIODS)
    res = ssi_cov(clean, FS, band_hz=(5, 150), max_order=40, remove_lines=False,
                  spectrum=False)
    for f, z in zip(F, Z):
        j = int(np.argmin(np.abs(res.frequency_hz - f)))
        assert abs(res.frequency_hz[j] - f) / f < 0.005, (f, res.frequency_hz)
        assert abs(res.damping_ratio[j] - z) / z < 0.20, (f, z, res.damping_ratio[j])
    # control: without the removal the comb hides or shifts a mode (SSI spends its orders
    # on the lines)
    raw = ssi_cov(y, FS, band_hz=(5, 150), max_order=40, remove_lines=False, spectrum=False)

    def within(r, f, z):
        d = np.abs(r.frequency_hz - f) / f
        j = int(np.argmin(d)) if d.size else None
        return j is not None and d[j] < 0.005 and abs(r.damping_ratio[j] - z) / z < 0.20

    assert not all(within(raw, f, z) for f, z in zip(F, Z))
