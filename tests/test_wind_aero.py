"""Aerodynamic torque (seed 003 eqs 10-13) and the reading of the empirical Cp (eq 11)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

from cmtools.wind import (MPH_SCALE, CpTable, CpWarning, WindSpec, aero_torque, cp_empirical,
                          time_grid, tip_speed_ratio, wind_speed)

R, RPM, BETA = 28.0, 18.0, 2.0
OMEGA = 2 * math.pi * RPM / 60


def _cp(u, reading):
    return cp_empirical(tip_speed_ratio(u, RPM, R), BETA, reading=reading)


def test_si_reading_matches_reference_numbers():
    # reference README D: lambda = 8.80 at 6 m/s, Cp = 0.348, T = 6.0e4 N m, Cp < 0 above 9.28
    lam = tip_speed_ratio(6.0, RPM, R)
    assert lam == pytest.approx(8.796, abs=1e-3)
    assert cp_empirical(lam, BETA, reading="si") == pytest.approx(0.348, abs=1e-3)
    assert brentq(lambda u: _cp(u, "si"), 5, 20) == pytest.approx(9.28, abs=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t = aero_torque(6.0, RPM, radius_m=R, pitch_deg=BETA, cp="si")
    assert t.torque_n_m == pytest.approx(6.0e4, rel=0.01)


def test_mph_reading_positive_to_21_m_s():
    assert brentq(lambda u: _cp(u, "mph"), 8, 40) == pytest.approx(20.76, abs=0.01)
    u = np.linspace(3, 20.5, 200)
    assert np.all(_cp(u, "mph") > 0)
    assert cp_empirical(8.0 / MPH_SCALE, 0.0) == pytest.approx(0.5 * 2.4 * math.exp(-1.36))


def test_torque_formula_eq13():
    u = np.array([5.0, 8.0, 12.0])
    t = aero_torque(u, RPM, radius_m=R, pitch_deg=BETA, air_density_kg_m3=1.2)
    expected = 1.2 * math.pi * R**2 * u**3 * _cp(u, "mph") / (2 * OMEGA)
    np.testing.assert_allclose(t.torque_n_m, expected, rtol=1e-12)
    np.testing.assert_allclose(t.power_w, t.torque_n_m * OMEGA, rtol=1e-12)


def test_table1_wind_gives_fig5d_scale_only_with_mph_reading():
    # Fig. 5d: positive aerodynamic torque on a x1e6 N m axis (figure_values in the JSON)
    spec = WindSpec.srikanth2016()
    w = wind_speed(spec, time_grid(10.0, 50.0), seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mph = aero_torque(w.speed, RPM, radius_m=R, pitch_deg=BETA, cp="mph")
    assert mph.torque_n_m.min() > 0
    assert 4e5 < mph.torque_n_m.max() < 2e6
    with pytest.warns(CpWarning, match="clipped"):
        si = aero_torque(w.speed, RPM, radius_m=R, pitch_deg=BETA, cp="si")
    # literal reading: the gust would drive the rotor backwards -> clipped to 0, flagged
    assert si.clipped.any() and si.torque_n_m.min() == 0.0
    assert si.torque_n_m.max() < 1e5


def test_cp_table_interpolates_and_clamps():
    tsr = np.linspace(2, 14, 25)
    pitch = np.array([0.0, 2.0, 4.0])
    tab = CpTable.from_empirical(tsr, pitch)
    np.testing.assert_allclose(tab(tsr, 2.0), cp_empirical(tsr, 2.0), rtol=1e-12)
    mid = 0.5 * (tsr[3] + tsr[4])
    assert tab(mid, 1.0) == pytest.approx(np.mean([cp_empirical(tsr[i], b) for i in (3, 4)
                                                  for b in (0.0, 2.0)]), rel=1e-12)
    with pytest.warns(CpWarning):
        tab(20.0, 2.0)
    t = aero_torque(8.0, RPM, radius_m=R, pitch_deg=BETA, cp=tab)
    direct = aero_torque(8.0, RPM, radius_m=R, pitch_deg=BETA)
    assert t.torque_n_m == pytest.approx(direct.torque_n_m, rel=2e-3)


def test_results_plot_and_frame():
    import matplotlib

    matplotlib.use("Agg")
    w = wind_speed(WindSpec.srikanth2016(), time_grid(10.0, 20.0), seed=0)
    ax = w.plot()
    assert ax.get_xlabel() == "time (s)" and "m/s" in ax.get_ylabel()
    assert list(w.to_frame().columns)[0] == "ramp_m_s"
    with pytest.warns(CpWarning):
        a = aero_torque(w.speed, RPM, radius_m=R, cp="si")
    ax = a.plot(w.t_s)
    assert "N m" in ax.get_ylabel() and len(ax.get_legend().get_texts()) == 2
    assert a.to_frame().shape == (w.t_s.size, 5)
