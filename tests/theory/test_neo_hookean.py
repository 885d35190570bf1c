"""The Neo-Hookean theory (theory.neo_hookean): n = m, t_cav at 5E/6, final radius by the growth law."""

import math

import pytest

from elastocav import get_preset
from elastocav.materials import UnsupportedModelError
from elastocav.theory import (
    common_growth_pressure,
    first_cavitation_time,
    predict_density,
    quasi_static_final_radius,
    solve_density,
    solve_density_many,
)
from elastocav.theory import symbolic as sy

#: The example of issue 9: the Fig. 3 Neo-Hookean set at alpha = 4.66e-6.
ISSUE_EXAMPLE = get_preset("fig3_neo_hookean").replace(alpha=4.66e-6)


def _closed_form(p):
    """t_cav and V_final written out by hand for the linear quench (module docstring)."""
    P_g = 5.0 / 6.0 * p.E
    c_sat_cav = p.c0 * math.exp(-P_g / p.c_in_kT)
    t_cav = (p.c0 - c_sat_cav) / p.alpha
    V = 4.0 / 3.0 * math.pi * p.R_cav**3 + (c_sat_cav - p.c_final) / (p.m * p.c_in)
    return t_cav, V


@pytest.mark.parametrize("name", ["fig2_neo_hookean", "fig3_neo_hookean"])
def test_prediction_is_n_equals_m_and_the_growth_law(name):
    p = get_preset(name)
    pred = predict_density(p)
    t_cav, V = _closed_form(p)
    assert pred.n == p.m  # every nucleated droplet grows: exactly m, no root finding
    # the same arithmetic in another order: a few ulp
    assert pred.t_cav == pytest.approx(t_cav, rel=1e-12)
    assert pred.V_final == pytest.approx(V, rel=1e-12)
    assert pred.R_final == pytest.approx((3 * V / (4 * math.pi)) ** (1 / 3), rel=1e-12)
    assert pred.t_bar == pred.t_cav and pred.threshold_limited  # n = m: every droplet grows
    assert pred.R_final_approx == pytest.approx((3 * p.delta_c / (4 * math.pi * p.m)) ** (1 / 3))


def test_issue_example_gives_the_neo_hookean_not_the_breakage_answer():
    """Issue 9: this returned the Breakage theory's n = 4.26e-6, R = 9.38 um."""
    pred = predict_density(ISSUE_EXAMPLE)
    assert pred.n == 7e-6
    # 7.99 um is the issue's value (printed to 3 digits), recomputed by _closed_form
    assert round(pred.R_final, 2) == 7.99
    assert predict_density(ISSUE_EXAMPLE.replace(pressure_law="breakage")).n == pytest.approx(
        4.26e-6, rel=1e-3
    )  # the Breakage answer at the same parameters, for contrast (issue 9: 4.26e-6)


def test_symbolic_derivation_agrees():
    p = get_preset("fig3_neo_hookean")
    S = sy.SYMBOLS
    expr = sy.derive_common_threshold_theory()
    values = {
        S.c0: p.c0,
        S.alpha: p.alpha,
        S.P_g: 5 * p.E / 6,
        S.c_in_kT: p.c_in_kT,
        S.delta_c: p.delta_c,
        S.c_in: p.c_in,
        S.m: p.m,
        S.R_cav: p.R_cav,
    }
    pred = predict_density(p)
    assert float(expr["t_cav"].subs(values)) == pytest.approx(pred.t_cav, rel=1e-12)
    assert float(expr["V_final"].subs(values)) == pytest.approx(pred.V_final, rel=1e-12)
    assert expr["n"] == S.m


def test_cavitation_time_is_when_c_eq_of_five_sixth_E_reaches_c0():
    p = get_preset("fig2_neo_hookean")
    t = first_cavitation_time(p)
    c_sat = p.c0 - p.alpha * t
    assert c_sat * math.exp(common_growth_pressure(p) / p.c_in_kT) == pytest.approx(p.c0, rel=1e-14)
    assert common_growth_pressure(p) == 5 * p.E / 6


def test_quasi_static_radius_closes_the_balance_and_bounds_the_growth_law():
    p = get_preset("fig3_neo_hookean")
    R = quasi_static_final_radius(p)
    V, V0 = 4 / 3 * math.pi * R**3, 4 / 3 * math.pi * p.ell**3
    c_eq = p.c_final * math.exp(float(p.material.pressure(R)) / p.c_in_kT)
    # brentq to xtol 1e-12 um on R: the balance closes to ~1e-12 relative
    assert c_eq + p.m * V == pytest.approx(p.c0 + p.m * V0, rel=1e-11)
    # the growth law counts c_sat(t_cav) - c_final as taken up, the end state leaves c_eq(P(R)) > c_sat
    # dissolved; measured: 8.02 um vs 7.99 um
    assert predict_density(p).R_final < R < predict_density(p).R_final_approx
    assert R == pytest.approx(8.02, abs=0.005)


def test_breakage_only_entry_points_refuse_a_common_threshold():
    with pytest.raises(UnsupportedModelError, match="neo-hookean"):
        solve_density_many(get_preset("fig3_neo_hookean"), alpha=[1e-5, 2e-5])
    with pytest.raises(UnsupportedModelError, match="breakage"):
        common_growth_pressure(get_preset("fig3_breakage"))
    assert solve_density(get_preset("fig3_neo_hookean")) == 7e-6
