r"""Symbolic derivations (sympy) of the SI theory: they derive, they do not type in.

* :func:`derive_transformed_equation` -- the shift :math:`\bar c = c + \alpha t\,p_\infty` turns the
  diffusion equation with a time-dependent boundary value into one with a constant source and a
  constant boundary value (SI Eq. [phi_dynamics_withSource]);
* :func:`derive_steady_profile` -- the steady radial solution of that equation in the cell
  :math:`R_\mathrm{cav} \le r \le L` with :math:`\bar c(R_\mathrm{cav}) = c_0 p_\infty` and
  :math:`\partial_r \bar c(L) = 0` (SI Eq. [phi_of_r]), by ``sympy.dsolve``;
* :func:`derive_t_bar` -- the time of SI Eq. [bar_t] from
  :math:`c_\mathrm{eq}(P_\mathrm{cav}^\mathrm{min} + \eta n/m, c_\mathrm{sat}(\bar t)) = c_0`;
* :func:`self_consistency_condition` -- the integrand and equation
  :math:`1 = 4\pi\int m\,\mathcal F(c(r),\bar t)\,r^2 dr`;
* :func:`derive_growth_law` -- :math:`V(t)` from the balance :math:`n c_\mathrm{in}\,dV/dt = \alpha`
  (Eq. [Droplet_long_term_growth]) and the final volume at :math:`t = \Delta c/\alpha`;
* :func:`derive_elastic_energy` -- :math:`F_E = \int P_E\, dV` for both pressure laws;
* :func:`derive_common_threshold_theory` -- the Neo-Hookean theory: t_cav from
  :math:`c_\mathrm{eq}(5E/6, c_\mathrm{sat}(t_\mathrm{cav})) = c_0`, n = m and the final volume by the
  growth law (:mod:`elastocav.theory.neo_hookean`).

The numerical functions in :mod:`elastocav.theory.density` and :mod:`elastocav.theory.free_energy`
are checked against these expressions in ``tests/theory/test_symbolic.py``.
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "SYMBOLS",
    "derive_common_threshold_theory",
    "derive_elastic_energy",
    "derive_growth_law",
    "derive_steady_profile",
    "derive_t_bar",
    "derive_transformed_equation",
    "radial_laplacian",
    "self_consistency_condition",
]


class _Symbols:
    """Namespace of the sympy symbols (one instance, :data:`SYMBOLS`)."""

    r = sp.Symbol("r", positive=True)
    t = sp.Symbol("t", nonnegative=True)
    D = sp.Symbol("D", positive=True)
    alpha = sp.Symbol("alpha", positive=True)
    L = sp.Symbol("L", positive=True)
    R_cav = sp.Symbol("R_cav", positive=True)
    c0 = sp.Symbol("c_0", positive=True)
    c_in = sp.Symbol("c_in", positive=True)
    c_in_kT = sp.Symbol("c_inkT", positive=True)
    P_inf = sp.Symbol("P_inf", nonnegative=True)
    P_cav_min = sp.Symbol("P_cav_min", positive=True)
    eta = sp.Symbol("eta", positive=True)
    m = sp.Symbol("m", positive=True)
    n = sp.Symbol("n", positive=True)
    delta_c = sp.Symbol("Delta_c", positive=True)
    t_cav = sp.Symbol("t_cav", nonnegative=True)
    E = sp.Symbol("E", positive=True)
    ell = sp.Symbol("ell", positive=True)
    R = sp.Symbol("R", positive=True)
    P_cav = sp.Symbol("P_cav", positive=True)
    P_g = sp.Symbol("P_g", positive=True)


#: The symbols used by every derivation (names as in the paper).
SYMBOLS = _Symbols()


def radial_laplacian(f: sp.Expr, r: sp.Symbol = SYMBOLS.r) -> sp.Expr:
    r"""Laplacian of a radially symmetric field, :math:`r^{-2}\partial_r(r^2\partial_r f)`."""
    return sp.diff(r**2 * sp.diff(f, r), r) / r**2


def _p_inf() -> sp.Expr:
    s = SYMBOLS
    return sp.exp(s.P_inf / s.c_in_kT)


def derive_transformed_equation() -> dict[str, sp.Expr]:
    r"""Show that :math:`\bar c = c + \alpha t\,p_\infty` obeys :math:`\partial_t\bar c = D\nabla^2\bar c + \alpha p_\infty`.

    Returns the source term (derived as :math:`\partial_t\bar c - D\nabla^2\bar c` for any c that solves
    :math:`\partial_t c = D\nabla^2 c`) and the transformed boundary value at :math:`R_\mathrm{cav}`,
    where :math:`c = c_\mathrm{sat}(t)p_\infty = (c_0 - \alpha t)p_\infty`.
    """
    s = SYMBOLS
    c = sp.Function("c")(s.r, s.t)
    c_bar = c + s.alpha * s.t * _p_inf()
    residual = sp.diff(c_bar, s.t) - s.D * radial_laplacian(c_bar)
    # use the diffusion equation of the dilute phase away from droplets: dc/dt = D lap c
    source = sp.simplify(residual.subs(sp.Derivative(c, s.t), s.D * radial_laplacian(c)).doit())
    boundary = sp.simplify((s.c0 - s.alpha * s.t) * _p_inf() + s.alpha * s.t * _p_inf())
    return {"source": source, "boundary_value": boundary}


def derive_steady_profile() -> dict[str, sp.Expr]:
    r"""Solve :math:`0 = D\nabla^2\bar c + \alpha p_\infty` with :math:`\bar c(R_\mathrm{cav}) = c_0p_\infty`, :math:`\bar c'(L)=0`.

    Returns ``c_bar`` (SI Eq. [phi_of_r]) and ``c`` = :math:`\bar c - \alpha t p_\infty`, the profile in the
    original variables.
    """
    s = SYMBOLS
    transformed = derive_transformed_equation()
    f = sp.Function("f")
    ode = sp.Eq(s.D * radial_laplacian(f(s.r)) + transformed["source"], 0)
    ics = {
        f(s.R_cav): transformed["boundary_value"],
        sp.diff(f(s.r), s.r).subs(s.r, s.L): 0,
    }
    solution = sp.dsolve(ode, f(s.r), ics=ics)
    c_bar = sp.simplify(solution.rhs)
    return {"c_bar": c_bar, "c": sp.simplify(c_bar - s.alpha * s.t * _p_inf()), "ode": ode}


def derive_t_bar() -> sp.Expr:
    r"""Solve :math:`c_\mathrm{sat}(\bar t)\exp((P_\mathrm{cav}^\mathrm{min}+\eta n/m)/c_\mathrm{in}k_BT) = c_0` for :math:`\bar t` (SI Eq. [bar_t])."""
    s = SYMBOLS
    tb = sp.Symbol("t_bar", positive=True)
    threshold = s.P_cav_min + s.eta * s.n / s.m  # threshold of the n-th weakest droplet: F = n/m
    (solution,) = sp.solve(sp.Eq((s.c0 - s.alpha * tb) * sp.exp(threshold / s.c_in_kT), s.c0), tb)
    return sp.simplify(solution)


def self_consistency_condition() -> dict[str, sp.Expr]:
    r"""The implicit relation for n: :math:`1 = 4\pi\int_{R_\mathrm{cav}}^L m\,\mathcal F(c(r),\bar t)\,r^2 dr`.

    Returns the cumulative distribution ``F`` (as a function of c and t, SI), the ``integrand`` with
    the profile and :math:`\bar t` substituted (valid where :math:`\mathcal F > 0`), and ``L`` in terms of n.
    """
    s = SYMBOLS
    c = sp.Symbol("c", positive=True)
    F = s.c_in_kT / s.eta * sp.log(c / (s.c0 - s.alpha * s.t)) - s.P_cav_min / s.eta
    profile = derive_steady_profile()["c"]
    tb = derive_t_bar()
    L_of_n = sp.cbrt(3 / (4 * sp.pi * s.n))
    integrand = 4 * sp.pi * s.m * F.subs(c, profile).subs(s.t, tb) * s.r**2
    return {"F": F, "integrand": integrand, "L": L_of_n, "t_bar": tb}


def derive_growth_law() -> dict[str, sp.Expr]:
    r"""Volume of cavitated droplets that take up all excess material, Eq. [Droplet_long_term_growth].

    Material balance per unit volume: :math:`n c_\mathrm{in}\,dV/dt = -dc_\mathrm{sat}/dt = \alpha`, with
    :math:`V(t_\mathrm{cav}) = V_\mathrm{cav}`. Returns ``V`` and the final volume at :math:`t = \Delta c/\alpha`
    with its large-droplet limit :math:`\Delta c/(n c_\mathrm{in})` (:math:`t_\mathrm{cav}, R_\mathrm{cav}\to 0`).
    """
    s = SYMBOLS
    V = sp.Function("V")
    v_cav = sp.Rational(4, 3) * sp.pi * s.R_cav**3
    solution = sp.dsolve(
        sp.Eq(s.n * s.c_in * sp.diff(V(s.t), s.t), s.alpha), V(s.t), ics={V(s.t_cav): v_cav}
    )
    volume = sp.expand(solution.rhs)
    final = sp.simplify(volume.subs(s.t, s.delta_c / s.alpha))
    approx = sp.limit(sp.limit(final, s.t_cav, 0), s.R_cav, 0)
    return {"V": volume, "V_final": final, "V_final_approx": approx}


def derive_elastic_energy() -> dict[str, sp.Expr]:
    r"""Elastic energy :math:`F_E(R) = \int_0^R P_E(R')\,4\pi R'^2 dR'` (so that :math:`\partial F_E/\partial V = P_E`).

    ``neo_hookean`` for :math:`R\ge\ell` (Eq. [NeoHookean_model], zero below ell) and ``breakage_ramp``
    for :math:`\ell\le R\le R_\mathrm{cav}`, ``breakage_broken`` for :math:`R > R_\mathrm{cav}` (Eq. [Breakage_model]).
    """
    s = SYMBOLS
    x = sp.Symbol("x", positive=True)
    p_nh = s.E * (sp.Rational(5, 6) - 2 * s.ell / (3 * x) - s.ell**4 / (6 * x**4))
    p_ramp = s.P_cav * (x - s.ell) / (s.R_cav - s.ell)
    nh = sp.integrate(p_nh * 4 * sp.pi * x**2, (x, s.ell, s.R))
    ramp = sp.integrate(p_ramp * 4 * sp.pi * x**2, (x, s.ell, s.R))
    broken = ramp.subs(s.R, s.R_cav) + sp.integrate(s.P_inf * 4 * sp.pi * x**2, (x, s.R_cav, s.R))
    return {
        "neo_hookean": sp.simplify(nh),
        "breakage_ramp": sp.simplify(ramp),
        "breakage_broken": sp.simplify(broken),
    }


def derive_common_threshold_theory() -> dict[str, sp.Expr]:
    r"""Theory for one growth threshold :math:`P_g` shared by all droplets (Neo-Hookean: 5E/6).

    The dilute phase stays at c0 until :math:`c_\mathrm{eq}(P_g, c_\mathrm{sat}(t_\mathrm{cav})) = c_0`
    (Eq. [Phi_eq], linear quench), solved for ``t_cav``; then every nucleated droplet grows, ``n`` = m,
    and the growth law (:func:`derive_growth_law`) at that n and t_cav gives ``V_final``; its
    large-droplet limit is ``V_final_approx`` = :math:`\Delta c/(m c_\mathrm{in})`.
    """
    s = SYMBOLS
    t = sp.Symbol("t", positive=True)
    (t_cav,) = sp.solve(sp.Eq((s.c0 - s.alpha * t) * sp.exp(s.P_g / s.c_in_kT), s.c0), t)
    growth = derive_growth_law()
    final = growth["V_final"].subs({s.n: s.m, s.t_cav: t_cav})
    return {
        "t_cav": sp.simplify(t_cav),
        "n": s.m,
        "V_final": sp.simplify(final),
        "V_final_approx": growth["V_final_approx"].subs(s.n, s.m),
    }
