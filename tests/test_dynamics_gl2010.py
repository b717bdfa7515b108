"""Seed 002 GL2010 fundamental-frequency check, eqs. (5)-(8) (reference README section B)."""

from __future__ import annotations

import math

import pytest

from cmtools.dynamics.gl2010 import gl2010_fundamental_frequency
from cmtools.errors import InputError


def test_paper_inputs_give_1p7275_hz_and_5p33_percent_not_4p8():
    r = gl2010_fundamental_frequency(blade_stiffness_nm_per_rad=1.64e8,
                                     drivetrain_stiffness_nm_per_rad=1.59e8,
                                     inertia_kg_m2=1.02e6, model_frequency_hz=1.64)
    assert r.stiffness_nm_per_rad == pytest.approx(1.2017e8, rel=1e-4)
    assert r.frequency_hz == pytest.approx(1.7275, abs=5e-5)
    assert r.deviation == pytest.approx(0.0533, abs=5e-5)
    assert abs(r.deviation - 0.048) > 0.005          # the paper's 4.8 % is not reproduced
    assert r.passed is False                          # 5.33 % > 5 %: the GL criterion fails
    # 4.8 % only follows from the truncated 1.72 Hz
    assert abs(1.64 - 1.72) / 1.64 == pytest.approx(0.0488, abs=1e-4)


def test_eq8_reduced_inertia_is_the_two_mass_closed_form():
    ib, ig, u = 1.0e7, 120.0, 100.0
    r = gl2010_fundamental_frequency(blade_stiffness_nm_per_rad=1e8,
                                     drivetrain_stiffness_nm_per_rad=1e8,
                                     blade_inertia_kg_m2=ib, generator_inertia_kg_m2=ig, ratio=u)
    j1, j2 = 3 * ib, ig * u ** 2
    assert r.inertia_kg_m2 == pytest.approx(j1 * j2 / (j1 + j2), rel=1e-12)
    k = 1 / (1 / 3e8 + 1 / 1e8)
    assert r.frequency_hz == pytest.approx(math.sqrt(k * (1 / j1 + 1 / j2)) / (2 * math.pi))
    assert r.deviation is None and r.passed is None


def test_bad_inputs():
    with pytest.raises(InputError, match="^blade_stiffness_nm_per_rad: must be a positive number"):
        gl2010_fundamental_frequency(blade_stiffness_nm_per_rad=0, drivetrain_stiffness_nm_per_rad=1,
                                     inertia_kg_m2=1)
    with pytest.raises(InputError, match="^inertia_kg_m2: required"):
        gl2010_fundamental_frequency(blade_stiffness_nm_per_rad=1, drivetrain_stiffness_nm_per_rad=1)
