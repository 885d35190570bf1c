r"""Beyond the SI theory: the self-consistency around a *grown* absorber (model ``"absorber"``).

The SI theory (:mod:`elastocav.theory.density`) evaluates its self-consistency condition,

.. math:: 1 = 4\pi\int_0^L m\,\mathcal F\bigl(c(r), \bar t\bigr)\, r^2\,\mathrm dr ,
   \qquad L = \left(\frac{3}{4\pi n}\right)^{1/3},

on the steady profile of Eq. [phi_of_r] around an absorber of radius :math:`R_\mathrm{cav}`. In the
simulations the droplet that cavitated first is not of that radius when the last droplets of its cell
decide whether to cavitate: between :math:`t_\mathrm{cav}` and :math:`\bar t` it has absorbed part of
the supersaturation of its cell (the cell model :mod:`elastocav.reduced` shows that letting it grow
halves n; ``docs/paper_discrepancies.md``). The profile depends on the absorber only through the
capacitance term :math:`\frac{\alpha L^3}{3D}(\frac1R-\frac1r)`, whose size at the far wall,
:math:`\alpha L^3/(3DR)`, sets how much supersaturation survives there; a grown absorber leaves less,
and fewer droplets cavitate per cell.

Equations (labels used in ``docs/beyond_si_theory.md``):

[A1] Excess at :math:`\bar t`. At the SI time :math:`\bar t` (Eq. [bar_t]), an undepleted cell holds
     the excess over the cavitated droplet's equilibrium :math:`c_\mathrm{eq}(P_\infty)=p_\infty c_\mathrm{sat}`,

     .. math:: s(\bar t) = c_0 - p_\infty c_\mathrm{sat}(\bar t)
        = c_0\left[1-\exp\left(-\frac{P_\mathrm{cav}^\mathrm{min}-P_\infty+\eta n/m}{c_\mathrm{in}k_BT}\right)\right].

[A2] Absorber volume. The absorber has taken the fraction :math:`\varphi` of the excess of its cell
     (volume 1/n):

     .. math:: V_\mathrm{abs}(n) = V_\mathrm{cav} + \varphi\,\frac{s(\bar t)}{n\,c_\mathrm{in}},
        \qquad R_\mathrm{abs} = \left(\frac{3V_\mathrm{abs}}{4\pi}\right)^{1/3} .

[A3] Self-consistency. The SI relation with :math:`R_\mathrm{cav} \to R_\mathrm{abs}(n)` in Eq.
     [phi_of_r] (the profile's inner boundary and the lower end of the integral); roots, bounds and
     the threshold-limited branch exactly as in :func:`~elastocav.theory.density.solve_density`.

[A4] Final volume (material balance at the end of the quench). The dilute phase holds
     :math:`p_\infty[c_0-\Delta c + \langle\Delta\rangle]` (the steady profile of Eq. [phi_of_r]
     around the final droplet, averaged over the cell, with the last rate of the protocol), the
     droplets that did not cavitate hold their ramp volume at the final driving, the rest is in the
     n cavitated droplets:

     .. math:: n\,c_\mathrm{in}\bar V = c_0 - p_\infty\bigl(c_0-\Delta c+\langle\Delta\rangle(\bar R)\bigr)
        - (m-n)\,c_\mathrm{in}\langle V_\mathrm{small}\rangle .

Dimensionless form. With the SI's groups -- :math:`\Pi_\eta = \eta n/(m\,c_\mathrm{in}k_BT)` (how far
up the threshold distribution the n-th droplet sits), :math:`\Pi_D = \alpha L^2/(D\,s)` (supply
during a diffusion time over the excess) and :math:`R/L` -- the absorber enters only via
:math:`R_\mathrm{abs}/L = (n V_\mathrm{cav} + \varphi\, s/c_\mathrm{in})^{1/3}(4\pi/3)^{-1/3}`, i.e.
through the one number :math:`\varphi` (a volume fraction of the cell's excess): :math:`\varphi = 0`
is the SI theory, :math:`\varphi = 1` an absorber that has taken all of it (the quasi-static limit,
which overshoots: the profile then holds less than the cell's material). :math:`\varphi` is
calibrated on the training points of the 3D reference ensemble (:data:`ABSORBED_FRACTION`, where its
provenance is recorded); it also absorbs the effect of the random (gamma-distributed) cell volumes,
which the single cell cannot represent.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from elastocav.geometry import cell_radius, sphere_radius, sphere_volume
from elastocav.materials import UnsupportedModelError
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.theory.density import (
    DensityPrediction,
    _Arrays,
    _residual,
    _sweep,
    check_cavitation_possible,
    check_numeric_range,
    density_upper_bound,
    first_cavitation_time,
    t_bar,
)
from elastocav.theory.neo_hookean import common_threshold_density, has_common_threshold

__all__ = [
    "ABSORBED_FRACTION",
    "absorber_radius",
    "absorber_residual",
    "excess_at_t_bar",
    "final_mean_volume",
    "predict_density_absorber",
    "solve_density_absorber",
    "solve_density_absorber_many",
]

#: phi of Eq. [A2]: the fraction of its cell's excess s(t_bar) that the first droplet has absorbed
#: when the constraint binds. Calibrated (least squares in log n) on the TRAINING points of the 3D
#: reference ensemble only; see docs/beyond_si_theory.md for the fit, its command and the
#: out-of-sample errors.
ABSORBED_FRACTION = 0.2

_GL16_X, _GL16_W = np.polynomial.legendre.leggauss(16)


# ------------------------------------------------------------------------------------- equations
def excess_at_t_bar(n, a: _Arrays):
    """s(t_bar) of Eq. [A1] in 1/nu: excess of undepleted solution over c_eq(P_inf) at t_bar."""
    return -a.c0 * np.expm1(-(a.P_cav_min - a.P_inf + a.eta_over_m * n) / a.c_in_kT)


def absorber_radius(n, a: _Arrays, c_in: float = 1.0, phi: float = ABSORBED_FRACTION):
    """R_abs(n) of Eq. [A2] in um: the sphere of volume V_cav + phi s(t_bar) / (n c_in)."""
    return sphere_radius(sphere_volume(a.R_cav) + phi * excess_at_t_bar(n, a) / (n * c_in))


def absorber_residual(
    n, a: _Arrays, linear_distribution: bool = False, *, c_in=1.0, phi=ABSORBED_FRACTION
):
    """G(n) of Eq. [A3]: the SI residual with the absorber R_abs(n) in place of R_cav."""
    n = np.asarray(n, dtype=float)
    R_abs = absorber_radius(n, a, c_in, phi)
    grown = dataclasses.replace(
        a, R_cav=np.broadcast_to(R_abs, np.broadcast_shapes(n.shape, a.R_cav.shape))
    )
    return _residual(n, grown, linear_distribution)


def _residual_for(params: Parameters, phi: float):
    return functools.partial(absorber_residual, c_in=params.c_in, phi=phi)


def solve_density_absorber(params: Parameters, *, phi: float = ABSORBED_FRACTION) -> float:
    """Density n (1/um^3) of cavitated droplets from Eq. [A3] (one parameter point).

    A law with one growth threshold for all droplets (Neo-Hookean) gives n = m, as the SI theory
    (every nucleated droplet grows; the 3D solver agrees). Raises
    :class:`~elastocav.theory.NoCavitationError` when no droplet reaches its threshold.
    """
    params.material.require("theory")
    if has_common_threshold(params):
        check_cavitation_possible(params)
        return common_threshold_density(params)
    check_cavitation_possible(params)
    check_numeric_range(params)
    return float(_sweep(params, {}, False, True, _residual_for(params, phi))[()])


def solve_density_absorber_many(
    params: Parameters, *, phi: float = ABSORBED_FRACTION, **arrays
) -> np.ndarray:
    """Vectorised :func:`solve_density_absorber`, like :func:`~elastocav.theory.solve_density_many`.

    ``phi`` may be an array too (broadcast with the parameter arrays is not done for it: pass a
    scalar). Points where no droplet cavitates give 0.0.
    """
    params.material.require("theory")
    if has_common_threshold(params):
        raise UnsupportedModelError(
            f"parameter pressure_law={params.material.name!r}: the absorber model sweeps the SI "
            "self-consistency; this law has one growth threshold and n = m"
        )
    return _sweep(params, arrays, False, True, _residual_for(params, phi))


def _mean_depletion(R, L, k):
    r"""<Delta> over the cell R < r < L of Eq. [phi_of_r]'s Delta(r) (k = alpha/(6D)), per cell volume:

    .. math:: \langle\Delta\rangle = \frac{3k}{L^3}\left[\frac{R^2(L^3-R^3)}3 - \frac{L^5-R^5}5
        + 2L^3\left(\frac{L^3-R^3}{3R} - \frac{L^2-R^2}2\right)\right]
    """
    return (
        3.0
        * k
        / L**3
        * (
            R**2 * (L**3 - R**3) / 3.0
            - (L**5 - R**5) / 5.0
            + 2.0 * L**3 * ((L**3 - R**3) / (3.0 * R) - (L**2 - R**2) / 2.0)
        )
    )


def _mean_small_volume(params: Parameters, n: float, g_final: float) -> float:
    """<V_small> of Eq. [A4]: mean volume (um^3) of the droplets that did not cavitate.

    Their thresholds are the upper part of the uniform distribution (above the n-th lowest); at the
    final driving g_final each sits where its intact pressure equals g_final (Breakage ramp).
    """
    material = params.material
    th = material.growth_thresholds()
    if th.high <= th.low:
        return 0.0
    lo = th.low + (th.high - th.low) * min(n / params.m, 1.0)
    P = 0.5 * (th.high - lo) * (_GL16_X + 1.0) + lo
    # ramp of Eq. [Breakage_model] inverted: g = P (R - ell)/(R_cav - ell)
    R = params.ell + (params.R_cav - params.ell) * np.minimum(g_final / P, 1.0)
    return float(0.5 * np.sum(_GL16_W * sphere_volume(R)))


def final_mean_volume(n: float, params: Parameters) -> float:
    """Mean volume (um^3) of a cavitated droplet at the end of the quench, Eq. [A4].

    Solved by fixed-point iteration for the final radius inside <Delta> (converges in a few steps:
    <Delta> ~ alpha L^3/(3 D R) is a small part of the balance).
    """
    alpha_last = params.rate_changes[-1][1] if params.rate_changes else params.alpha
    c_final = params.c0 - params.delta_c
    kT = params.c_in_kT
    p_inf = np.exp(params.material.cavitated_pressure() / kT)
    L = float(cell_radius(n))
    k = alpha_last / (6.0 * params.D)
    V = params.delta_c / (n * params.c_in)
    for _ in range(8):
        R = min(float(sphere_radius(V)), L)
        depletion = float(_mean_depletion(R, L, k))
        g_final = params.material.cavitated_pressure() + kT * np.log1p(depletion / c_final)
        small = 0.0 if has_common_threshold(params) else _mean_small_volume(params, n, g_final)
        V = (
            params.c0 - p_inf * (c_final + depletion) - max(params.m - n, 0.0) * params.c_in * small
        ) / (n * params.c_in)
    return V


def predict_density_absorber(
    params: Parameters, *, phi: float = ABSORBED_FRACTION
) -> DensityPrediction:
    """The absorber model's prediction: n (Eq. [A3]), final radius (Eq. [A4]) and the SI's times.

    ``R_final`` is the radius of the mean final volume of Eq. [A4]; ``V_final`` that volume;
    ``t_bar`` the SI time of Eq. [bar_t] at this n (where the constraint is evaluated).
    """
    n = solve_density_absorber(params, phi=phi)
    protocol = CoolingProtocol.from_parameters(params)
    t_cav = first_cavitation_time(params)
    tb = t_cav if has_common_threshold(params) else float(t_bar(n, params))
    v_final = final_mean_volume(n, params)
    limited = has_common_threshold(params) or n >= density_upper_bound(params) * (1 - 1e-12)
    L = float(cell_radius(n))
    return DensityPrediction(
        n=n,
        L=L,
        t_bar=tb,
        t_cav=t_cav,
        t_final=protocol.t_final,
        V_final=v_final,
        R_final=float(sphere_radius(v_final)),
        R_final_approx=float(sphere_radius(params.delta_c / (n * params.c_in))),
        material_fraction=n * params.c_in * v_final / params.c0,
        mean_distance=2.0 * L,
        threshold_limited=bool(limited),
        params=params,
    )
