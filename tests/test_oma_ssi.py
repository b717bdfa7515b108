"""SSI-cov and FDD on broadband-driven structures with known modes (tests/_oma_synth.py).

Tolerances: frequency 0.5 % (the issue's). Damping: the estimate's relative standard deviation
is about ``1 / sqrt(zeta omega T)`` (the record holds ``zeta omega T`` decay times); for the
records here that is 3-9 % above 10 Hz and 9-11 % below (e.g. 1.6 Hz, 3 %, 600 s: 1/sqrt(181)
= 0.074), so 20 % above 10 Hz and 35 % below are two to three standard deviations. The
frequency's relative standard deviation is about ``0.3 x 2 zeta / sqrt(2 zeta f T)``
(measured over seeds: 0.27 % at 2 zeta f T = 44); the records are long enough (600-900 s for
the modes under 2 Hz) that 0.5 % is two standard deviations or more.
"""

import numpy as np
import pytest

from _oma_synth import response, structure
from cmtools.errors import InputError
from cmtools.oma import fdd, mac, mpc, ssi_cov

# module-scoped fixtures are built once: the module runs on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("oma_ssi")

SETS = [
    # (frequencies Hz, damping ratios, channels, fs Hz, duration s, tones Hz, seed)
    ((1.6, 12.0, 31.0, 47.0, 88.0), (0.03, 0.015, 0.01, 0.02, 0.012), 6, 400.0, 600.0,
     (25.2, 75.6), 1),
    ((1.85, 4.4, 55.4, 187.8, 255.1), (0.02, 0.02, 0.003, 0.005, 0.0065), 8, 800.0, 900.0,
     (83.84, 167.67, 251.51 - 10.0), 2),
    ((18.0, 21.0, 140.0, 310.0), (0.02, 0.02, 0.01, 0.015), 5, 1000.0, 240.0,
     (100.0, 200.0, 300.0), 3),
]


def _match(found, true_f, tol):
    out = []
    for f in true_f:
        j = int(np.argmin(np.abs(found - f)))
        out.append(j if abs(found[j] - f) / f <= tol else None)
    return out


@pytest.fixture(scope="module", params=range(len(SETS)), ids=["set-low", "set-close", "set-fast"])
def case(request):
    f, z, l, fs, T, tones, seed = SETS[request.param]
    f, z = np.array(f), np.array(z)
    phi = structure(f, z, l, seed)
    y = response(f, z, phi, fs, T, seed, tones_hz=tones, tone_rms=[1.0] * len(tones))
    band = (1.0, 0.4 * fs)
    res = ssi_cov(y, fs, band_hz=band, spectrum=False, max_order=60, remove_lines=False)
    return f, z, phi, y, fs, T, tones, band, res


def test_ssi_finds_every_mode(case):
    f, z, phi, y, fs, T, tones, band, res = case
    m = _match(res.frequency_hz, f, 0.005)
    assert all(j is not None for j in m), (res.frequency_hz, f)
    for j, fi, zi, p in zip(m, f, z, phi.T):
        tol = 0.20 if fi > 10 else 0.35
        assert abs(res.damping_ratio[j] - zi) / zi <= tol, (fi, res.damping_ratio[j], zi)
        assert mac(res.shapes[:, j], p) > 0.95
        assert res.mpc[j] > 0.9                      # real modes (proportional damping)
    # the tones are identified too, with (near) zero damping: never within 0.5 % of a mode
    for t in tones:
        j = int(np.argmin(np.abs(res.frequency_hz - t)))
        assert abs(res.frequency_hz[j] - t) / t < 1e-4
        assert abs(res.damping_ratio[j]) < 5e-4


def test_ssi_uncertainty_covers_the_error(case):
    f, z, phi, y, fs, T, tones, band, res = case
    m = _match(res.frequency_hz, f, 0.005)
    err = np.array([(res.frequency_hz[j] - fi) / res.frequency_std_hz[j] for j, fi in zip(m, f)])
    # batch-means standard errors: the true frequency within 4 sigma for every mode
    assert np.all(np.isfinite(err)) and np.all(np.abs(err) < 4), err


def test_fdd_finds_the_well_separated_modes(case):
    f, z, phi, y, fs, T, tones, band, _ = case
    res = fdd(y, fs, band_hz=band, resolution_hz=max(0.02, f.min() * z.min() / 2))
    for fi, zi in zip(f, z):
        others = np.delete(f, np.flatnonzero(f == fi))
        # separated by more than 5 half-power bandwidths (2 zeta f) from its neighbours
        if np.min(np.abs(others - fi)) < 5 * 2 * zi * fi:
            continue
        j = int(np.argmin(np.abs(res.frequency_hz - fi)))
        assert abs(res.frequency_hz[j] - fi) / fi <= 0.005, (fi, res.frequency_hz)


def test_shape_measures_closed_forms():
    a = np.array([1.0, -2.0, 0.5])
    assert mac(a, 3 * a) == pytest.approx(1.0)
    assert mac(a, np.array([2.0, 1.0, 0.0])) == pytest.approx(0.0)
    assert mpc(a * np.exp(0.7j)) == pytest.approx(1.0)             # any real mode, rotated
    assert mpc(np.array([1.0, 1j])) == pytest.approx(0.0)           # 90 degrees apart


def test_wrong_input_is_one_line():
    with pytest.raises(InputError, match="band_hz"):
        ssi_cov(np.random.default_rng(0).normal(size=(3, 5000)), 100.0, band_hz=(10, 80))
    with pytest.raises(InputError, match="max_order"):
        ssi_cov(np.random.default_rng(0).normal(size=(3, 5000)), 100.0, max_order=0)
    with pytest.raises(InputError, match="constant"):
        ssi_cov(np.ones((2, 5000)), 100.0)


def test_line_removal_keeps_the_modes_and_drops_the_tones(case):
    f, z, phi, y, fs, T, tones, band, _ = case
    res = ssi_cov(y, fs, band_hz=band, spectrum=False, max_order=60)     # remove_lines=True
    m = _match(res.frequency_hz, f, 0.005)
    assert all(j is not None for j in m), (res.frequency_hz, f)
    for j, fi, zi in zip(m, f, z):
        assert abs(res.damping_ratio[j] - zi) / zi <= (0.20 if fi > 10 else 0.35)
    # a tone is removed, or what is left of it is a narrow pole (|zeta| < 1e-3), which
    # natural_frequencies labels a harmonic
    for t in tones:
        near = np.abs(res.frequency_hz - t) / t <= 1e-3
        assert np.all(np.abs(res.damping_ratio[near]) < 1e-3), (t, res.frequency_hz[near])
