"""Seed 000 (Zhang, Li, Du) power-split drivetrain with the shipped assumed parameters.

Table 1 (../shared/reference/seed000_zhang_li_du.json): eigenvalues against the main-shaft
stiffness K_H. The preset was fitted to the K_H = 1e5 column and s1 at 9e5; the other K_H
columns are predictions.
"""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.dynamics.powersplit import (
    ASSUMED, PowerSplitParameters, control_motor_speed, power_split_model,
)
from cmtools.errors import InputError


def _split(poles):
    osc = sorted([s for s in poles if s.imag > 1e-9], key=lambda s: s.imag)
    real = sorted([s.real for s in poles if abs(s.imag) <= 1e-9])
    return osc, real


def test_structure_nine_states_three_inputs_one_structural_zero():
    ss = power_split_model()
    assert ss.states == ("omega_R", "omega_G", "omega_S", "omega_1g", "omega_31", "omega_32",
                         "phi_H", "phi_G", "phi_S")
    assert ss.inputs == ("T_R", "T_G", "T_S")
    p = ss.poles()
    assert np.sum(np.abs(p) < 1e-9) == 1                          # s9 = 0 (kinematic constraint)
    # the constraint omega_31 - i_312 omega_32 - c omega_1g is conserved: its row of A is zero
    g = np.zeros(9)
    g[3], g[4], g[5] = -ASSUMED.c, 1.0, -ASSUMED.i_312
    assert np.abs(g @ ss.A).max() < 1e-9 * np.abs(ss.A).max()


def test_table1_im_s1_tracks_sqrt_kh_and_others_stay(reference):
    t = reference("seed000_zhang_li_du")["table_1_eigenvalues"]
    kh = t["K_H"]["value"]
    ev = t["eigenvalues"]
    base = None
    for j, k in enumerate(kh):
        osc, real = _split(power_split_model(K_H=k).poles())
        s1, s5, s3 = osc
        assert s1.imag == pytest.approx(ev["s1,2"][j][1], abs=0.02)
        others = np.array([s3.imag, s5.imag, real[0], real[1]])
        if base is None:
            base = others
            assert s3.imag == pytest.approx(449.4, rel=1e-3)
            assert s5.imag == pytest.approx(259.2, rel=1e-3)
            assert s1.real == pytest.approx(-0.04, abs=5e-3)
            assert real[0] == pytest.approx(-15.03, rel=1e-3)
            assert real[1] == pytest.approx(-0.03, rel=2e-2)
        assert np.abs(others / base - 1).max() < 0.01
    # and the printed points scale as sqrt(K_H) (log-log slope 0.5)
    im = [_split(power_split_model(K_H=k).poles())[0][0].imag for k in kh]
    slope = np.polyfit(np.log(kh), np.log(im), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.01)


def test_user_parameters_and_validation():
    p = PowerSplitParameters(J_R=4e6)
    assert power_split_model(p).poles().size == 9
    with pytest.raises(InputError, match="^J_G: must be positive"):
        PowerSplitParameters(J_G=0.0)
    with pytest.raises(InputError, match="^K_H: must be positive"):
        power_split_model(K_H=-1.0)


def test_two_speed_kinematics():
    # generator and rotor speeds fix the control-motor speed through Eq. 3
    w32 = control_motor_speed(None, 2.0, 157.0)
    assert 157.0 - ASSUMED.i_312 * w32 - ASSUMED.c * 2.0 == pytest.approx(0.0, abs=1e-12)
