"""Seed 001 (Gambier 2017) Table 3 from the state-space family with the implied parameters.

The reference JSON (../shared/reference/seed001_gambier2017.json, README section C) holds the
reconstructed Table 3: natural frequencies |p| in rad/s per model. The implied parameters
were fitted to 3M-R1 only; every other model is a prediction.
"""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.dynamics.nrel5mw import (
    FIG8, IMPLIED, MODEL_NAMES, TABLE1, TABLE2_PRINTED, Seed001Parameters, fit_implied_parameters,
    nrel5mw_model,
)
from cmtools.errors import InputError


@pytest.fixture(scope="module")
def table3(reference):
    rows = reference("seed001_gambier2017")["table_3_model_properties"]["rows"]
    return {r["model"]: r for r in rows}


def _rel(model, row):
    w = model.natural_frequencies_rad_s()
    ref = np.array(row["natural_frequencies_rad_s"])
    assert w.size == ref.size
    return np.abs(w / ref - 1)


def test_model_orders_and_states_are_the_papers():
    orders = {n: nrel5mw_model(n).order for n in MODEL_NAMES}
    assert orders == {"1M-R1": 1, "2M-R1": 4, "3M-R1": 5, "3M-R2": 6, "4M-R2": 7, "4M-R3": 8,
                      "5M-R3": 9}
    assert nrel5mw_model("3M-R1").states == ("omega_r", "omega_xh", "nx th_r - th_xh", "omega_g",
                                             "th_xh - th_g")
    assert nrel5mw_model("2M-R1").states == ("omega_r", "nx th_r - th_xh", "omega_g",
                                             "th_xh - th_g")


def test_3m_r1_fit_and_2m_r1_prediction(table3):
    # 3M-R1 was fitted (residual 2e-5); 2M-R1 is a prediction with no refit
    assert _rel(nrel5mw_model("3M-R1"), table3["3M-R1"]).max() < 5e-5
    assert _rel(nrel5mw_model("2M-R1"), table3["2M-R1"]).max() < 1e-4
    zeta = np.nanmin(nrel5mw_model("2M-R1").damping_ratios())
    assert zeta == pytest.approx(table3["2M-R1"]["row_labelled_smallest_time_constant"], abs=2e-4)


def test_refit_reproduces_the_shipped_implied_constants():
    fit = fit_implied_parameters()
    assert fit["residual"] < 3e-5
    for k in ("Je", "Dhss", "Bg", "Dlss"):
        assert fit[k] == pytest.approx(IMPLIED[k], rel=1e-4)


@pytest.mark.parametrize("name", ["3M-R2", "4M-R2"])
def test_r2_models_predicted_within_half_a_percent(table3, name):
    assert _rel(nrel5mw_model(name), table3[name]).max() < 5e-3


@pytest.mark.parametrize("name", ["4M-R3", "5M-R3"])
def test_r3_models_need_ten_times_the_printed_blade_tip_inertia(table3, name):
    ten = _rel(nrel5mw_model(name, Seed001Parameters.implied(tip_factor=10)), table3[name])
    assert ten.max() < 5e-3
    printed = _rel(nrel5mw_model(name, Seed001Parameters.implied()), table3[name])
    # printed Jb_tip: slow pole 0.159 vs 0.0948 and 16.4 vs 7.43 rad/s
    assert printed.max() > 1.0 and printed[0] > 0.5
    # with the x10 tip the rotor totals 1.92 Jr (unphysical, recorded)
    p = Seed001Parameters.implied(tip_factor=10)
    total = p.Jh + 3 * (p.Jb_root + p.Jb + p.Jb_tip)
    assert total / TABLE1["Jr"] == pytest.approx(1.92, abs=0.005)


def test_1m_r1_pole_is_minus_b_e_over_j_dt_not_b_dt(table3):
    printed_pole = -table3["1M-R1"]["natural_frequencies_rad_s"][0]   # -1.4369
    eq12 = nrel5mw_model("1M-R1").poles()[0].real
    assert eq12 == pytest.approx(-0.1713, abs=2e-4)             # B_dt with implied frictions
    assert nrel5mw_model("1M-R1", Seed001Parameters.printed()).poles()[0].real == \
        pytest.approx(-0.3207, abs=2e-4)                          # B_dt with printed frictions
    be = nrel5mw_model("1M-R1", rigid_friction="B_e").poles()[0].real
    assert be == pytest.approx(printed_pole, rel=2e-4)           # the paper's finding
    assert abs(eq12 / printed_pole - 1) > 0.8


def test_printed_table2_does_not_reproduce_table3(table3):
    w = nrel5mw_model("3M-R1", Seed001Parameters.printed()).natural_frequencies_rad_s()
    ref = np.array(table3["3M-R1"]["natural_frequencies_rad_s"])
    # printed: 0.0022, 0.32, 14.26, 2.1e10 rad/s against 0.1715, 13.953, 328.4, 12217
    assert w[0] == pytest.approx(0.0022, abs=1e-4)
    assert w[-1] > 1e10
    assert np.abs(w / ref - 1).max() > 1e5
    assert TABLE2_PRINTED["Dhss"] == TABLE2_PRINTED["Klss"]      # the duplicated value
    # Khss reading confirmed: series(Klss, nx^2 Khss) = Ke
    ke = 1 / (1 / TABLE2_PRINTED["Klss"] + 1 / (TABLE1["nx"] ** 2 * TABLE2_PRINTED["Khss"]))
    assert ke == pytest.approx(TABLE1["Ke"], rel=2e-6)


def test_fig8_split_reproduces_the_rotor_inertia():
    total = TABLE1["Jh"] + 3 * (FIG8["Jb_root"] + FIG8["Jb"])
    assert total == pytest.approx(TABLE1["Jr"], rel=2e-6)


def test_bad_parameters_and_names():
    with pytest.raises(InputError, match="^name: must be one of"):
        nrel5mw_model("9M-R9")
    with pytest.raises(InputError, match="^Jr: must be positive"):
        Seed001Parameters(Jr=-1.0)
    with pytest.raises(InputError, match="^rigid_friction"):
        nrel5mw_model("1M-R1", rigid_friction="x")


def test_2m_r1_poles_match_the_printed_poles_with_the_decimal_moved(table3):
    # printed "-1.3507 +- i 1.3893": the imaginary part is 13.893 (misplaced decimal)
    row = table3["2M-R1"]
    poles = nrel5mw_model("2M-R1").poles()
    upper = [p for p in poles if p.imag >= 0]
    for ref in row["poles_reconstructed_upper_half_plane"]:
        s = complex(ref["re"], ref["im"])
        best = min(upper, key=lambda p: abs(p - s))
        assert abs(best - s) <= 1e-4 * abs(s) + 5e-5       # printed to 5 significant digits
    assert max(p.imag for p in poles) == pytest.approx(13.893, abs=5e-4)
