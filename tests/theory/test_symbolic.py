"""The sympy derivations satisfy their equations, and the numerical functions agree with them."""

import numpy as np
import pytest
import sympy as sp

from elastocav import Parameters, get_preset
from elastocav.materials.breakage import breakage_elastic_energy
from elastocav.materials.neo_hookean import neo_hookean_elastic_energy
from elastocav.theory import symbolic as sy
from elastocav.theory.density import density_residual, growth_law_volume, steady_profile, t_bar

S = sy.SYMBOLS


def _values(p: Parameters, n: float):
    return {
        S.D: p.D,
        S.alpha: p.alpha,
        S.R_cav: p.R_cav,
        S.c0: p.c0,
        S.P_inf: p.P_inf,
        S.c_in_kT: p.c_in_kT,
        S.L: float(np.cbrt(3 / (4 * np.pi * n))),
        S.n: n,
        S.m: p.m,
        S.eta: p.eta,
        S.P_cav_min: p.P_cav_min,
        S.c_in: p.c_in,
        S.delta_c: p.delta_c,
    }


def test_steady_profile_solves_its_ode_and_boundary_conditions():
    c_bar = sy.derive_steady_profile()["c_bar"]
    source = sy.derive_transformed_equation()["source"]
    assert sp.simplify(S.D * sy.radial_laplacian(c_bar) + source) == 0
    assert sp.simplify(sp.diff(c_bar, S.r).subs(S.r, S.L)) == 0
    assert sp.simplify(c_bar.subs(S.r, S.R_cav) - S.c0 * sp.exp(S.P_inf / S.c_in_kT)) == 0


def test_derived_profile_is_the_si_equation():
    c_bar = sy.derive_steady_profile()["c_bar"]
    si = (
        S.c0
        + S.alpha / (6 * S.D) * (S.R_cav**2 - S.r**2)
        + S.alpha * S.L**3 / (3 * S.D) * (1 / S.R_cav - 1 / S.r)
    ) * sp.exp(S.P_inf / S.c_in_kT)
    assert sp.simplify(c_bar - si) == 0


def test_transformation_removes_the_moving_boundary_value():
    out = sy.derive_transformed_equation()
    assert sp.simplify(out["source"] - S.alpha * sp.exp(S.P_inf / S.c_in_kT)) == 0
    assert S.t not in out["boundary_value"].free_symbols


@pytest.mark.parametrize("name", ["fig2_breakage", "fig3_breakage"])
def test_numeric_profile_and_t_bar_match_symbolic(name):
    p = get_preset(name)
    n = 1.2e-5
    values = _values(p, n)
    c = sp.lambdify((S.r, S.t), sy.derive_steady_profile()["c"].subs(values), "numpy")
    r = np.linspace(p.R_cav, values[S.L], 7)
    assert steady_profile(r, 150.0, n, p) == pytest.approx(c(r, 150.0), rel=1e-13)
    assert float(t_bar(n, p)) == pytest.approx(float(sy.derive_t_bar().subs(values)), rel=1e-13)


def test_residual_matches_symbolic_integrand():
    p = get_preset("fig2_breakage")
    n = 1.0e-5
    values = _values(p, n)
    cond = sy.self_consistency_condition()
    integrand = sp.lambdify(S.r, cond["integrand"].subs(values), "numpy")
    r = np.linspace(p.R_cav, values[S.L], 200001)
    # the symbolic integrand is the paper's uncapped F; keep only F > 0 (F < 1 holds here)
    f = np.maximum(integrand(r), 0.0)
    assert np.max(f / (4 * np.pi * p.m * r**2)) < 1
    trapezoid = np.trapezoid(f, r) - 1.0
    # trapezoid with h = 1.2e-4 um on an integrand with one kink: error ~h^2 f'' L, far below 1e-6
    assert float(density_residual(n, p)) == pytest.approx(trapezoid, rel=1e-6)


def test_growth_law_matches_symbolic():
    law = sy.derive_growth_law()
    p = Parameters()
    n, t_cav = 1.4e-5, 62.7
    values = {**_values(p, n), S.t_cav: t_cav}
    for t in [100.0, 500.0, 853.0]:
        expected = float(law["V"].subs(values).subs(S.t, t))
        assert float(growth_law_volume(t, n, p, t_cav=t_cav)) == pytest.approx(expected, rel=1e-13)
    assert sp.simplify(law["V_final_approx"] - S.delta_c / (S.c_in * S.n)) == 0


def test_elastic_energies_match_symbolic_and_give_pressure():
    e = sy.derive_elastic_energy()
    vals = {S.E: 186e3, S.ell: 0.1, S.R_cav: 1.0, S.P_cav: 186e3, S.P_inf: 155e3}
    for R in [0.3, 0.8]:
        assert float(neo_hookean_elastic_energy(R, 186e3, 0.1)) == pytest.approx(
            float(e["neo_hookean"].subs({**vals, S.R: R})), rel=1e-13
        )
        assert float(breakage_elastic_energy(R, 0.1, 1.0, 186e3, 155e3)) == pytest.approx(
            float(e["breakage_ramp"].subs({**vals, S.R: R})), rel=1e-13
        )
    assert float(breakage_elastic_energy(3.0, 0.1, 1.0, 186e3, 155e3)) == pytest.approx(
        float(e["breakage_broken"].subs({**vals, S.R: 3.0})), rel=1e-13
    )
    # dF_E/dV = P_E (SI Eq. [Classical_description]) for the Neo-Hookean law
    dF_dV = sp.diff(e["neo_hookean"], S.R) / (4 * sp.pi * S.R**2)
    p_nh = S.E * (sp.Rational(5, 6) - 2 * S.ell / (3 * S.R) - S.ell**4 / (6 * S.R**4))
    assert sp.simplify(dF_dV - p_nh) == 0
