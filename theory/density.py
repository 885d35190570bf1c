r"""Density n of cavitated droplets from the SI self-consistency condition.

The SI ("Theoretical estimation of cavitated droplet density n") replaces the many-droplet problem by
one cavitated droplet of radius R_cav at the centre of a spherical cell of radius

.. math:: L = \left(\frac{3}{4\pi n}\right)^{1/3}

with a no-flux wall, in which the depletion profile is steady (Eq. [phi_of_r]). The cell is
self-consistent when exactly one further droplet has its threshold exceeded there,

.. math:: 1 = 4\pi\int_0^L m\,\mathcal F\bigl(c(r), \bar t\bigr)\, r^2\,\mathrm dr ,

at the time :math:`\bar t` of Eq. [bar_t]. With :math:`\Delta(r) = \frac{\alpha}{6D}(R_\mathrm{cav}^2-r^2)
+ \frac{\alpha L^3}{3D}(\frac1{R_\mathrm{cav}}-\frac1r)` and
:math:`p_\infty = e^{P_\infty/c_\mathrm{in}k_BT}` the profile is
:math:`c(r,t) = p_\infty[c_\mathrm{sat}(t) + \Delta(r)]`, so that

.. math:: \mathcal F = \frac{c_\mathrm{in}k_BT\,\log(1+\Delta/c_\mathrm{sat}(\bar t)) - (P_\mathrm{cav}^\mathrm{min}-P_\infty)}{\eta}

where positive. :math:`\Delta` increases monotonically on :math:`[R_\mathrm{cav}, L]`, and
:math:`\mathcal F = 0` for :math:`r \le R_\mathrm{cav}` (there :math:`c \le c_\mathrm{eq}(P_\infty)`),
so the integral runs from the radius :math:`r_0` where :math:`\mathcal F` turns positive. We cap
:math:`\mathcal F` at 1: it is the cumulative distribution of thresholds uniform in
:math:`[P_\mathrm{cav}^\mathrm{min}, P_\mathrm{cav}^\mathrm{min}+\eta]`, which the simulations draw;
the paper's linear form is its expansion and agrees wherever :math:`\mathcal F<1`. The split at
:math:`r_0` and at the radius :math:`r_1` of the cap leaves a smooth integrand, integrated by
Gauss-Legendre quadrature to round-off.

Roots and the physical bound. Eq. [bar_t] defines :math:`\bar t` as the time at which the n-th
weakest droplet (threshold :math:`P_\mathrm{cav}^\mathrm{min}+\eta n/m`) would cavitate in
undepleted solution (:math:`c = c_0`). That time lies inside the quench only while this threshold is
below the largest driving :math:`g_\mathrm{max} = c_\mathrm{in}k_BT\log(c_0/(c_0-\Delta c))` of the
quench; a droplet with a higher threshold never cavitates, whatever the depletion (the dilute
concentration never exceeds c0). Hence at most

.. math:: n_\mathrm{thr} = m\,\frac{g_\mathrm{max}-P_\mathrm{cav}^\mathrm{min}}{\eta}

droplets per volume can cavitate, besides :math:`n\le m` (there are no more droplets) and
:math:`L\ge R_\mathrm{cav}`. The self-consistency relation is therefore solved on
:math:`(0, n_\mathrm{hi}]`, :math:`n_\mathrm{hi} = \min(m, n_\mathrm{thr}, n_\mathrm{cell})`; beyond it
:math:`\bar t` would fall after the end of the quench and the relation extrapolates a profile that
never exists. (Without this bound the residual of heterogeneous meshes, eta/m >~ 7e6 E for the Fig. 2
set, has its root at such extrapolated times and levels off at n ~ 4e-7 1/um^3 for any eta, and
above 1e11 E the capped F even puts the root at n ~ m: n was not monotone in eta.)

The residual :math:`G(n)` is :math:`+\infty` for :math:`n\to 0`. The physical root is the smallest
n with :math:`G=0` -- the lowest density at which no more droplets cavitate (main text) -- found by a
log-spaced scan from below followed by regula falsi (Illinois) on log n. Since :math:`\bar t` grows
with n, :math:`G` can turn positive again close to :math:`L\to R_\mathrm{cav}`: those roots are
spurious. When :math:`G > 0` on the whole of :math:`(0, n_\mathrm{hi}]` the depletion cannot stop
cavitation before the quench ends; cavitation is then limited by the thresholds and the answer is the
bound :math:`n = n_\mathrm{hi}` ("every droplet whose threshold the quench reaches cavitates"). This
is the limit of vanishing depletion (fast quench, slow diffusion, or cells much wider than the
diffusion length sqrt(D t_final)); the dynamic cell model approaches it from below (1.34e-8 vs
n_thr = 1.43e-8 1/um^3 at eta/m = 1e9 E, tests/theory/test_density.py), and n is continuous and
monotone across the switch because both branches decrease with eta/m and meet where
:math:`G(n_\mathrm{thr}) = 0`.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from elastocav.geometry import cell_radius, sphere_radius, sphere_volume
from elastocav.kinetics import (
    equilibrium_concentration,
    pressure_from_concentration,
    saturation_for_equilibrium,
)
from elastocav.materials import UnsupportedModelError
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.results import Result
from elastocav.theory.estimates import nucleation_driving_strength
from elastocav.theory.neo_hookean import common_threshold_density, has_common_threshold

__all__ = [
    "DensityPrediction",
    "NoCavitationError",
    "check_cavitation_possible",
    "check_numeric_range",
    "cumulative_threshold_distribution",
    "density_residual",
    "density_upper_bound",
    "first_cavitation_time",
    "growth_law_volume",
    "predict_density",
    "solve_density",
    "solve_density_many",
    "steady_profile",
    "t_bar",
]

#: Gauss-Legendre order of the self-consistency integral; 48 nodes agree with 96 to ~1e-14
#: relative on the paper's parameter sets (tests/theory/test_density.py).
QUADRATURE_NODES = 48
#: Points of the log-spaced scan in n over (1e-12 m, m] that brackets the physical root.
SCAN_POINTS = 64
#: Relative tolerance on n of :func:`solve_density` (the issue asks for 1e-10).
RTOL = 1e-12
#: The scan spans 12 decades below the bound n_hi; keep it (and L^3 ~ 1/n) within normal floats.
_N_HI_MIN = 1e-280


class NoCavitationError(ValueError):
    """No droplet cavitates: the weakest threshold is never reached during the quench.

    This happens when :math:`P_\\mathrm{cav}^\\mathrm{min} \\ge c_\\mathrm{in}k_BT \\log(c_0/(c_0-\\Delta c))`:
    even at the end of the quench the equilibrium concentration of the softest droplet exceeds c0.
    The physical density of cavitated droplets is then 0.
    """


# ------------------------------------------------------------------------------------- equations
def t_bar(n, params: Parameters):
    r"""Time at which the n-th droplet's equilibrium concentration reaches c0, SI Eq. [bar_t]:

    .. math:: \bar t = \frac{c_0}{\alpha}\left[1-\exp\left(\frac{-P_\mathrm{cav}^\mathrm{min}-\eta n/m}{c_\mathrm{in}k_BT}\right)\right]
    """
    n = np.asarray(n, dtype=float)
    law = params.material.self_consistency_inputs()
    return (
        -params.c0
        / params.alpha
        * np.expm1(-(law["P_cav_min"] + law["eta_over_m"] * n) / params.c_in_kT)
    )


def first_cavitation_time(params: Parameters) -> float:
    r"""Time t_cav at which the softest droplet cavitates: c_eq(P_g^min, c_sat(t)) = c0, for the full protocol.

    P_g^min is the lowest growth threshold of the law (Breakage: P_cav^min, where this is
    :math:`\bar t` of Eq. [bar_t] at n = 0; Neo-Hookean: 5E/6, when all droplets start to grow).
    """
    check_cavitation_possible(params)
    P_min = params.material.growth_thresholds().low
    c_needed = saturation_for_equilibrium(params.c0, P_min, params.c_in_kT)
    return float(CoolingProtocol.from_parameters(params).time_of(c_needed))


def steady_profile(r, t, n, params: Parameters):
    r"""Steady depletion profile around a cavitated droplet in its cell, SI Eq. [phi_of_r]:

    .. math:: c(r,t) = \left[c_\mathrm{sat}(t) + \frac{\alpha}{6D}(R_\mathrm{cav}^2-r^2) + \frac{\alpha L^3}{3D}\left(\frac1{R_\mathrm{cav}}-\frac1r\right)\right] e^{P_\infty/c_\mathrm{in}k_BT}

    (the SI's :math:`\bar c(r) - \alpha t\, e^{P_\infty/c_\mathrm{in}k_BT}`) for the linear quench with
    rate ``params.alpha`` (c_sat = c0 - alpha t). Derived in :func:`elastocav.theory.symbolic.derive_steady_profile`.
    """
    r = np.asarray(r, dtype=float)
    c_sat = params.c0 - params.alpha * np.asarray(t, dtype=float)
    depletion = _depletion(r, cell_radius(n), params.alpha / (6.0 * params.D), params.R_cav)
    return equilibrium_concentration(params.P_inf, c_sat + depletion, params.c_in_kT)


def cumulative_threshold_distribution(c, c_sat, params: Parameters):
    r"""Fraction of nucleated droplets whose threshold is below concentration c (SI, after Eq. [Cummulative_distribution_SI]):

    .. math:: \mathcal F(c,t) = \left[\frac{c_\mathrm{in}k_BT}{\eta}\log\frac{c}{c_\mathrm{sat}(t)} - \frac{P_\mathrm{cav}^\mathrm{min}}{\eta}\right]\Theta(\cdot)

    capped at 1 (thresholds uniform in :math:`[P_\mathrm{cav}^\mathrm{min}, P_\mathrm{cav}^\mathrm{min}+\eta]`):
    the CDF :meth:`~elastocav.materials.Material.threshold_cdf` of the law's growth thresholds at
    the driving strength c_in kT log(c/c_sat) (a step at 5E/6 for Neo-Hookean).
    """
    P = pressure_from_concentration(np.asarray(c, dtype=float), c_sat, params.c_in_kT)
    return params.material.threshold_cdf(P)


def growth_law_volume(t, n, params: Parameters, t_cav: float | None = None):
    r"""Volume of a cavitated droplet, Eq. [Droplet_long_term_growth], for any protocol:

    .. math:: V(t) = V_\mathrm{cav} + \frac{c_\mathrm{sat}(t_\mathrm{cav}) - c_\mathrm{sat}(t)}{n\,c_\mathrm{in}}

    which is :math:`V_\mathrm{cav} + \alpha(t-t_\mathrm{cav})/(n c_\mathrm{in})` for the linear quench
    (the cavitated droplets take up all excess material). ``t_cav`` defaults to
    :func:`first_cavitation_time`. Derived in :func:`elastocav.theory.symbolic.derive_growth_law`.
    """
    protocol = CoolingProtocol.from_parameters(params)
    t_cav = first_cavitation_time(params) if t_cav is None else t_cav
    t = np.maximum(np.asarray(t, dtype=float), t_cav)
    v_cav = sphere_volume(params.R_cav)
    return v_cav + (protocol.c_sat(t_cav) - protocol.c_sat(t)) / (
        np.asarray(n, dtype=float) * params.c_in
    )


def _depletion(r, L, k, R_cav):
    """Delta(r): the alpha-dependent part of Eq. [phi_of_r], k = alpha/(6D) (arrays broadcast).

    Monotone increasing on [R_cav, L]: dDelta/dr = 2k (L^3/r^2 - r) >= 0. k multiplies the bracket
    (not each term), so that for an extreme quench (k -> inf) Delta overflows to +inf, not to inf - inf.
    """
    shape = (R_cav**2 - r**2) + 2.0 * L**3 * (1.0 / R_cav - 1.0 / r)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.where(shape > 0, k * shape, 0.0)


# --------------------------------------------------------------------------- residual, vectorised
@dataclass(frozen=True)
class _Arrays:
    """Parameters as broadcastable float arrays (one entry per parameter point of a sweep)."""

    alpha: np.ndarray
    D: np.ndarray
    R_cav: np.ndarray
    c0: np.ndarray
    delta_c: np.ndarray
    c_in_kT: np.ndarray
    P_cav_min: np.ndarray
    P_inf: np.ndarray
    m: np.ndarray
    eta_over_m: np.ndarray

    @classmethod
    def of(cls, params: Parameters, **overrides) -> _Arrays:
        values = {
            k: np.asarray(overrides.get(k, getattr(params, k)), dtype=float)
            for k in cls.__annotations__
        }
        shape = np.broadcast_shapes(*(v.shape for v in values.values()))
        return cls(**{k: np.broadcast_to(v, shape) for k, v in values.items()})

    def __getitem__(self, index) -> _Arrays:
        return _Arrays(**{k: getattr(self, k)[index] for k in self.__annotations__})

    def expand(self) -> _Arrays:
        return _Arrays(**{k: getattr(self, k)[..., None] for k in self.__annotations__})


def _depletion_root(target, L, k, R, lo, hi):
    r"""r in [lo, hi] with Delta(r) = target, elementwise (Delta(lo) <= target <= Delta(hi) on
    [R, L], where Delta increases; elsewhere the value is not used by the callers).

    Delta(r) = target is the cubic :math:`r^3 - p\,r + q = 0` with
    :math:`p = R^2 + 2L^3/R - \mathrm{target}/k`, :math:`q = 2L^3` (multiply Delta by -r/k). Its
    three real roots are :math:`t_j = 2\sqrt{p/3}\cos((\varphi + 2\pi j)/3)`,
    :math:`\cos\varphi = -\tfrac32 (q/p)\sqrt{3/p}`: t_0 > 0 the largest, t_1 < 0, and the
    middle one, where Delta crosses the target upwards, is taken from Vieta's
    :math:`t_0 t_1 t_2 = -q`, free of the cancellation of its trigonometric form when R << L.
    One Newton step on Delta polishes it to round-off. Errors in these radii enter the integral
    only at second order (the integrand is continuous across them).
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        q = 2.0 * L**3
        p = R**2 + q / R - target / k
        s = np.sqrt(p / 3.0)
        phi = np.arccos(np.maximum(np.minimum(-1.5 * q / (p * s), 1.0), -1.0))
        x = -q / (4.0 * s * s * np.cos(phi / 3.0) * np.cos((phi + 2.0 * np.pi) / 3.0))
        slope = 2.0 * k * (L**3 / x**2 - x)
        step = (k * ((R**2 - x**2) + q * (1.0 / R - 1.0 / x)) - target) / slope
        # a vanishing slope (the double root at r = L) or an overflowed Delta (k -> inf)
        x = np.where(np.isfinite(step) & (slope > 0), x - step, x)
        # no root inside (target above Delta(L)): the bracket's upper end, as a bisection gives
        x = np.where(np.isfinite(x), x, hi)
    return np.minimum(np.maximum(x, lo), hi)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(QUADRATURE_NODES)


def _log1p_ratio(delta, c_sat, log_c_sat):
    """log(1 + delta/c_sat), also where c_sat has underflowed to 0 (then log(delta) - log(c_sat))."""
    tiny = np.finfo(float).tiny
    with np.errstate(over="ignore"):
        direct = np.log1p(delta / np.maximum(c_sat, tiny))
    return np.where(c_sat > 1e-280, direct, np.log(np.maximum(delta, tiny)) - log_c_sat)


def _depletion_root_float(target: float, L: float, k: float, R: float, lo: float, hi: float):
    """:func:`_depletion_root` for one point in float arithmetic (the same steps)."""
    q = 2.0 * L**3
    p = R**2 + q / R - target / k
    s = math.sqrt(p / 3.0)
    phi = math.acos(max(min(-1.5 * q / (p * s), 1.0), -1.0))
    x = -q / (4.0 * s * s * math.cos(phi / 3.0) * math.cos((phi + 2.0 * math.pi) / 3.0))
    slope = 2.0 * k * (L**3 / x**2 - x)
    if slope > 0:
        step = (k * ((R**2 - x**2) + q * (1.0 / R - 1.0 / x)) - target) / slope
        if math.isfinite(step):
            x = x - step
    if not math.isfinite(x):
        x = hi
    return min(max(x, lo), hi)


def _residual_float(n: float, a: _Arrays, linear_distribution: bool) -> float:
    """:func:`_residual` at one point: the per-point quantities in float arithmetic, the quadrature
    in numpy (the same equations and steps; the root finder calls it about ten times per solve,
    and numpy's per-call overhead on 1-element arrays was most of its cost). Raises
    ``OverflowError``/``ValueError``/``ZeroDivisionError`` at the floating-point edges, where
    :func:`_residual` takes over."""
    alpha, D, R, c0, kT, P_cav_min, P_inf, m, eta_over_m = (
        float(np.ravel(getattr(a, name))[0])
        for name in (
            "alpha",
            "D",
            "R_cav",
            "c0",
            "c_in_kT",
            "P_cav_min",
            "P_inf",
            "m",
            "eta_over_m",
        )
    )
    L = float(cell_radius(n))
    eta = eta_over_m * m
    log_c_sat = math.log(c0) - (P_cav_min + eta_over_m * n) / kT  # c_sat(t_bar), Eq. [bar_t]
    c_sat = math.exp(log_c_sat)
    gap = (P_cav_min - P_inf) / kT
    k = alpha / (6.0 * D)
    L = max(L, R)
    d_on = c_sat * math.expm1(gap)
    d_full = c_sat * math.expm1(min(gap + eta / kT, 700.0))
    shape_L = (R**2 - L**2) + 2.0 * L**3 * (1.0 / R - 1.0 / L)
    d_L = k * shape_L if shape_L > 0 else 0.0
    r0 = _depletion_root_float(d_on, L, k, R, R, L) if d_L > d_on else L
    capped = d_L > d_full and not linear_distribution
    r1 = _depletion_root_float(d_full, L, k, R, r0, L) if capped else L
    half = 0.5 * (r1 - r0)
    x = half * (_GL_X + 1.0) + r0
    d_x = _depletion(x, L, k, R)
    with np.errstate(over="ignore"):
        F = (kT * _log1p_ratio(d_x, c_sat, log_c_sat) - (P_cav_min - P_inf)) / eta
    if not linear_distribution:
        F = np.minimum(np.maximum(F, 0.0), 1.0)
    integral = half * float(np.dot(_GL_W, F * x**2)) + (L**3 - r1**3) / 3.0
    return 4.0 * np.pi * m * integral - 1.0


def _residual(n: np.ndarray, a: _Arrays, linear_distribution: bool = False) -> np.ndarray:
    """G(n) = 4 pi m int F(c(r), t_bar) r^2 dr - 1, elementwise (n and the arrays of ``a`` broadcast).

    ``linear_distribution=True`` uses the paper's uncapped linear F (for comparison only).
    One point (every array of size 1) goes through :func:`_residual_float`.
    """
    if n.size == 1 and all(np.size(getattr(a, name)) == 1 for name in _Arrays.__annotations__):
        shape = np.broadcast_shapes(
            n.shape, *(np.shape(getattr(a, f)) for f in _Arrays.__annotations__)
        )
        try:
            return np.full(shape, _residual_float(float(n.reshape(-1)[0]), a, linear_distribution))
        except (OverflowError, ValueError, ZeroDivisionError):
            pass
    L = cell_radius(n)
    kT = a.c_in_kT
    eta = a.eta_over_m * a.m
    log_c_sat = np.log(a.c0) - (a.P_cav_min + a.eta_over_m * n) / kT  # c_sat(t_bar), Eq. [bar_t]
    c_sat = np.exp(log_c_sat)  # may underflow to 0 for very heterogeneous meshes in small cells
    gap = (a.P_cav_min - a.P_inf) / kT
    k = a.alpha / (6.0 * a.D)
    R = a.R_cav + 0.0 * L
    L = np.maximum(L, R)

    d_on = c_sat * np.expm1(gap)  # F turns positive here
    # F reaches its cap 1 here; beyond exp(700) no Delta can reach it (and expm1 would overflow)
    d_full = c_sat * np.expm1(np.minimum(gap + eta / kT, 700.0))
    d_L = _depletion(L, L, k, R)
    r0 = np.where(d_L > d_on, _depletion_root(d_on, L, k, R, R, L), L)
    capped = (d_L > d_full) & (not linear_distribution)
    r1 = np.where(capped, _depletion_root(d_full, L, k, R, r0, L), L)
    half = 0.5 * (r1 - r0)
    x = half[..., None] * (_GL_X + 1.0) + r0[..., None]
    d_x = _depletion(x, L[..., None], k[..., None], R[..., None])
    # Eq. [Cummulative_distribution] on [r0, r1], where it lies in [0, 1] (the cap of
    # cumulative_threshold_distribution does not bite), in the log1p form that keeps its precision
    with np.errstate(over="ignore"):
        F = (
            kT[..., None] * _log1p_ratio(d_x, c_sat[..., None], log_c_sat[..., None])
            - (a.P_cav_min - a.P_inf)[..., None]
        ) / eta[..., None]
    if not linear_distribution:
        # exactly 0 <= F <= 1 there; the clip removes round-off that a tiny eta amplifies
        F = np.clip(F, 0.0, 1.0)
    integral = half * np.sum(_GL_W * F * x**2, axis=-1) + (L**3 - r1**3) / 3.0
    with np.errstate(over="ignore"):  # +inf: a huge cell, still "more than one droplet"
        return 4.0 * np.pi * a.m * integral - 1.0


# ------------------------------------------------------------------------------------ root finding
_OK, _NO_CAVITATION, _UNBRACKETED, _AT_BOUND, _OUT_OF_RANGE = 0, 1, 2, 3, 4


def check_cavitation_possible(params: Parameters) -> None:
    """Raise :class:`NoCavitationError` if even the softest droplet never cavitates during the quench.

    The largest driving strength of the quench is c_in kT log(c0/(c0 - delta_c)) (the SI's nucleation
    estimate, :func:`~elastocav.theory.estimates.nucleation_driving_strength`); a droplet cavitates
    only if its threshold is below it.
    """
    P_min = params.material.growth_thresholds().low
    if P_min >= nucleation_driving_strength(params.c0, params.delta_c, params.c_in_kT):
        raise NoCavitationError(_no_cavitation_message(params))


def _no_cavitation_message(params: Parameters) -> str:
    g_max = nucleation_driving_strength(params.c0, params.delta_c, params.c_in_kT)
    material = params.material
    P_min = material.growth_thresholds().low
    return (
        f"no droplet cavitates: {material.lowest_growth_threshold}={P_min:g} Pa ({material.title}) "
        "must be below the largest driving "
        f"c_in_kT*log(c0/(c0-delta_c)) = {g_max:g} Pa reached at the end of the quench; n = 0"
    )


def _upper_bound(a: _Arrays, linear_distribution: bool, bounded: bool = True) -> np.ndarray:
    """n_hi = min(m, n_thr, n_cell) of the module docstring, elementwise (the uncapped linear F is
    not bounded by m; ``bounded=False`` drops n_thr, the paper's relation as printed)."""
    g_max = a.c_in_kT * np.log(a.c0 / (a.c0 - a.delta_c))
    n_threshold = (g_max - a.P_cav_min) / a.eta_over_m
    n_cell = (1.0 - 1e-12) * 3.0 / (4.0 * np.pi * a.R_cav**3)
    n_hi = np.minimum(n_threshold, n_cell) if bounded else n_cell
    return n_hi if linear_distribution else np.minimum(a.m, n_hi)


def density_upper_bound(params: Parameters, *, linear_distribution: bool = False) -> float:
    r"""Largest density the self-consistency relation is solved for, 1/um^3 (module docstring):

    .. math:: n_\mathrm{hi} = \min\Bigl(m,\ m\frac{g_\mathrm{max}-P_\mathrm{cav}^\mathrm{min}}{\eta},\ \frac{3}{4\pi R_\mathrm{cav}^3}\Bigr)

    At most this many droplets per volume can cavitate: there are m, only those with thresholds below
    the quench's largest driving g_max can cavitate at all, and a cell must hold its droplet.
    :func:`solve_density` returns it when depletion does not stop cavitation before the quench ends.
    """
    check_cavitation_possible(params)
    return float(_upper_bound(_flat(params), linear_distribution)[0])


def _scan(log_hi: np.ndarray, b: _Arrays, linear_distribution: bool, residual=_residual):
    """Log-spaced scan of G over 12 decades below the bound, moved down by 12 decades for the rows
    where G <= 0 at its lower end (the smallest root is lower still: very slow quenches), until
    n = 1e-280 1/um^3 (beyond which the row is unbracketed)."""
    window = np.linspace(-12.0 * np.log(10.0), 0.0, SCAN_POINTS)
    u = log_hi[:, None] + window
    G = residual(np.exp(u), b.expand(), linear_distribution)
    low = np.flatnonzero(G[:, 0] <= 0)
    while low.size:
        u_low = u[low, 0][:, None] + window - window[-1]
        keep = u_low[:, 0] >= np.log(_N_HI_MIN)
        low, u_low = low[keep], u_low[keep]
        if not low.size:
            break
        u[low] = u_low
        G[low] = residual(np.exp(u_low), b[low].expand(), linear_distribution)
        low = low[G[low, 0] <= 0]
    return u, G


def _solve(
    a: _Arrays, linear_distribution: bool = False, bounded: bool = True, residual=_residual
) -> tuple[np.ndarray, np.ndarray]:
    """Physical roots n (1/um^3) and status codes for every parameter point of ``a`` (1D arrays).

    ``residual(n, arrays, linear_distribution)`` is the self-consistency residual G(n): the SI's
    :func:`_residual` by default; :mod:`elastocav.theory.absorber` passes its own (same signs,
    same bounds)."""
    size = a.alpha.size
    n_out = np.zeros(size)
    status = np.full(size, _OK)
    g_max = a.c_in_kT * np.log(a.c0 / (a.c0 - a.delta_c))
    status[a.P_cav_min >= g_max] = _NO_CAVITATION
    todo = np.flatnonzero(status == _OK)
    if todo.size == 0:
        return n_out, status
    b = a[todo]
    with np.errstate(over="ignore", under="ignore"):
        n_hi = _upper_bound(b, linear_distribution, bounded)
    out_of_range = ~(np.isfinite(n_hi) & (n_hi > _N_HI_MIN))
    n_hi = np.where(out_of_range, 1.0, n_hi)
    log_hi = np.log(n_hi)
    u, G = _scan(log_hi, b, linear_distribution, residual)
    # G = +inf (a huge cell holds more droplets than floats count) is still positive; NaN is not
    out_of_range |= np.any(np.isnan(G), axis=1)
    crossing = (G[:, :-1] > 0) & (G[:, 1:] <= 0)
    bracketed = crossing.any(axis=1) & (G[:, 0] > 0) & ~out_of_range
    # G > 0 up to the bound: depletion does not stop cavitation before the quench ends
    at_bound = ~crossing.any(axis=1) & np.all(G > 0, axis=1) & ~out_of_range
    j = np.argmax(crossing, axis=1)
    rows = np.arange(todo.size)
    lo, hi = u[rows, j], u[rows, j + 1]
    f_lo, f_hi = G[rows, j], G[rows, j + 1]
    # Illinois regula falsi on log n; [lo, hi] always brackets the root
    for _ in range(200):
        active = (np.abs(hi - lo) > RTOL) & (f_hi != 0) & bracketed
        if not active.any():
            break
        idx = np.flatnonzero(active)
        with np.errstate(invalid="ignore"):
            c = hi[idx] - f_hi[idx] * (hi[idx] - lo[idx]) / (f_hi[idx] - f_lo[idx])
        # bisect while the left end's residual has overflowed
        c = np.where(np.isfinite(f_lo[idx]), c, 0.5 * (lo[idx] + hi[idx]))
        # (every row still active, e.g. a single point: the arrays as they are)
        f_c = residual(np.exp(c), b if idx.size == rows.size else b[idx], linear_distribution)
        flip = f_c * f_hi[idx] < 0
        lo[idx] = np.where(flip, hi[idx], lo[idx])
        f_lo[idx] = np.where(flip, f_hi[idx], 0.5 * f_lo[idx])
        hi[idx], f_hi[idx] = c, f_c
    n_out[todo] = np.where(at_bound, n_hi, np.exp(hi))
    status[todo[~bracketed & ~at_bound]] = _UNBRACKETED
    status[todo[at_bound]] = _AT_BOUND
    status[todo[out_of_range]] = _OUT_OF_RANGE
    n_out[status == _OUT_OF_RANGE] = np.nan
    return n_out, status


def density_residual(n, params: Parameters, *, linear_distribution: bool = False):
    r"""Self-consistency residual :math:`G(n) = 4\pi\int_0^L m\mathcal F(c(r),\bar t) r^2 dr - 1` (vectorised in n).

    ``linear_distribution=True``: the paper's uncapped linear F, kept for comparison.
    """
    n = np.asarray(n, dtype=float)
    if np.any(~(n > 0)):
        raise ValueError(f"parameter n={n!r} outside the allowed range: n > 0 (1/um^3)")
    return _residual(n, _Arrays.of(params), linear_distribution)


def solve_density(
    params: Parameters, *, linear_distribution: bool = False, bounded: bool = True
) -> float:
    """Density n (1/um^3) of cavitated droplets: the physical root of the SI self-consistency relation.

    The smallest root in (0, n_hi], or n_hi (:func:`density_upper_bound`) when the residual stays
    positive up to it (module docstring: depletion then does not stop cavitation, the thresholds
    do). n is therefore at most m and at most m (g_max - P_cav_min)/eta.

    By default the threshold distribution is the capped CDF of uniform thresholds.
    ``linear_distribution=True`` solves the paper's relation with the uncapped linear F, for
    comparison: it agrees where F < 1 in the whole cell and can exceed m (more cavitated droplets
    than nucleated ones) for fast quenches of homogeneous meshes (tests/theory/test_density.py).

    Converges to a relative tolerance of 1e-12 on n. Raises :class:`NoCavitationError` when no
    droplet reaches its threshold during the quench, and ``ValueError`` naming the parameter when
    the parameters leave the floating-point range of the theory (:func:`check_numeric_range`, or a
    root below 1e-280 1/um^3: n ~ alpha/D for slow quenches, e.g. alpha = 1e-300).

    ``bounded=False`` drops the bound n <= m (g_max - P_cav_min)/eta: the paper's relation as
    printed, whose root can put t_bar after the end of the quench (heterogeneous meshes, fast
    quenches) and is then not monotone in eta/m; kept for comparison only.

    The law comes from ``params.material``: a law that supports no ``"theory"`` raises
    :class:`~elastocav.materials.UnsupportedModelError`; one whose growth threshold is the same for
    every droplet (Neo-Hookean: 5E/6) gives n = m (:mod:`elastocav.theory.neo_hookean`).
    """
    params.material.require("theory")
    if has_common_threshold(params):
        check_cavitation_possible(params)
        return common_threshold_density(params)
    return _solve_cached(params, linear_distribution, bounded)


@functools.lru_cache(maxsize=4096)
def _solve_cached(params: Parameters, linear_distribution: bool, bounded: bool = True) -> float:
    return _solve_one(params, linear_distribution, bounded)


def _solve_one(
    params: Parameters, linear_distribution: bool, bounded: bool = True, residual=_residual
) -> float:
    """The physical root at one parameter point (:func:`_solve`), its failures as exceptions
    naming the parameter; ``residual`` as in :func:`_solve`."""
    check_numeric_range(params)
    n, status = _solve(_flat(params), linear_distribution, bounded, residual)
    if status[0] == _NO_CAVITATION:
        raise NoCavitationError(_no_cavitation_message(params))
    if status[0] == _OUT_OF_RANGE:
        raise ValueError(
            "parameters outside the floating-point range of the density theory (the residual is "
            f"not finite between 1e-12 n_hi and n_hi): {params!r}"
        )
    if status[0] == _UNBRACKETED:
        raise ValueError(_below_range_message(params))
    return float(n[0])


def _below_range_message(params: Parameters) -> str:
    return (
        f"parameter alpha={params.alpha!r} is outside the allowed range of the density theory: "
        f"the root lies below n = {_N_HI_MIN:g} 1/um^3 (the residual is <= 0 down to there); n falls "
        "as alpha/D for slow quenches, so alpha/D must be larger "
        f"(here alpha/D = {params.alpha / params.D:.3g})"
    )


def check_numeric_range(params: Parameters) -> None:
    """Raise ``ValueError`` naming the parameter when the theory cannot be evaluated in floating point.

    The scan of :func:`solve_density` runs over 12 decades below n_hi = min(m, n_thr, n_cell)
    (:func:`density_upper_bound`), so each of the three must exceed 1e-280 1/um^3: m > 1e-280,
    R_cav < (3/(4 pi 1e-280))^(1/3) = 1.3e93 um, and eta_over_m < (g_max - P_cav_min) * 1e280.
    These are limits of the number format, not of the physics (which has no length or density
    scale there); every parameter set of the paper is 80 decades or more inside them.
    """
    if params.P_cav_min >= nucleation_driving_strength(params.c0, params.delta_c, params.c_in_kT):
        return  # NoCavitationError is the answer, whatever the scales
    g_max = nucleation_driving_strength(params.c0, params.delta_c, params.c_in_kT)
    limits = [
        ("m", params.m, params.m > _N_HI_MIN, f"> {_N_HI_MIN:g} 1/um^3 for the density theory"),
        (
            "R_cav",
            params.R_cav,
            3.0 / (4.0 * math.pi) / params.R_cav**3 > _N_HI_MIN if params.R_cav < 1e100 else False,
            f"< {(3.0 / (4.0 * math.pi * _N_HI_MIN)) ** (1 / 3):.3g} um for the density theory",
        ),
        (
            "eta_over_m",
            params.eta_over_m,
            (g_max - params.P_cav_min) / params.eta_over_m > _N_HI_MIN,
            f"< (g_max - P_cav_min) / {_N_HI_MIN:g} = {(g_max - params.P_cav_min) / _N_HI_MIN:.3g} "
            "Pa um^3 for the density theory",
        ),
    ]
    for name, value, ok, allowed in limits:
        if not ok:
            raise ValueError(f"parameter {name}={value!r} is outside the allowed range: {allowed}")


def _flat(params: Parameters, **arrays) -> _Arrays:
    a = _Arrays.of(params, **{**params.material.self_consistency_inputs(), **arrays})
    return _Arrays(**{k: np.ravel(getattr(a, k)).copy() for k in _Arrays.__annotations__})


_SWEEP_CHUNK = 256


def solve_density_many(
    params: Parameters, *, linear_distribution: bool = False, bounded: bool = True, **arrays
) -> np.ndarray:
    """Vectorised :func:`solve_density` over parameter points: ``solve_density_many(p, alpha=[...])``.

    Keyword arrays (any of alpha, D, R_cav, c0, delta_c, c_in_kT, P_cav_min, P_inf, m, eta_over_m)
    broadcast against each other; other values come from ``params``. Returns n with the broadcast
    shape; points where no droplet cavitates give exactly 0.0 (see :class:`NoCavitationError`).
    Inputs are not validated pointwise beyond finiteness and positivity; use Parameters for that.
    Only for laws with spread thresholds (the SI self-consistency; Breakage).
    """
    material = params.material
    material.require("theory")
    if has_common_threshold(params):
        raise UnsupportedModelError(
            f"parameter pressure_law={material.name!r}: solve_density_many sweeps the SI "
            f"self-consistency; the {material.title} law has one growth threshold and n = m"
        )
    return _sweep(params, arrays, linear_distribution, bounded, _residual)


def _sweep(params: Parameters, arrays: dict, linear_distribution: bool, bounded: bool, residual):
    """Body of :func:`solve_density_many` for any self-consistency residual (see :func:`_solve`)."""
    material = params.material
    unknown = set(arrays) - set(_Arrays.__annotations__)
    if unknown:
        raise ValueError(
            f"unknown sweep parameter(s) {sorted(unknown)}; allowed: {sorted(_Arrays.__annotations__)}"
        )
    a = _Arrays.of(params, **{**material.self_consistency_inputs(), **arrays})
    shape = a.alpha.shape
    flat = _flat(params, **arrays)
    for k in _Arrays.__annotations__:
        v = getattr(flat, k)
        lower = 0.0 if k == "P_inf" else np.nextafter(0.0, 1.0)
        if not np.all(np.isfinite(v) & (v >= lower)):
            raise ValueError(f"parameter {k} has values outside the allowed range: finite and > 0")
    if np.any(flat.P_inf >= flat.P_cav_min):
        raise ValueError("parameter P_inf outside the allowed range: P_inf < P_cav_min")
    if flat.alpha.size == 0:
        return np.zeros(shape)
    # chunks keep the (points, scan, quadrature) work arrays small (~5 MB) and in cache
    chunks = [
        _solve(flat[i : i + _SWEEP_CHUNK], linear_distribution, bounded, residual)
        for i in range(0, flat.alpha.size, _SWEEP_CHUNK)
    ]
    n = np.concatenate([c[0] for c in chunks])
    status = np.concatenate([c[1] for c in chunks])
    if np.any(status == _OUT_OF_RANGE):
        raise ValueError(
            "parameters outside the floating-point range of the density theory at points "
            f"{np.flatnonzero(status == _OUT_OF_RANGE)} (see check_numeric_range)"
        )
    if np.any(status == _UNBRACKETED):
        raise ValueError(
            "parameter alpha outside the allowed range of the density theory at points "
            f"{np.flatnonzero(status == _UNBRACKETED)}: the root lies below n = {_N_HI_MIN:g} 1/um^3 "
            "(alpha/D too small)"
        )
    return n.reshape(shape)


# ------------------------------------------------------------------------------- full prediction
@dataclass(frozen=True, eq=False)
class DensityPrediction(Result):
    """What the SI theory predicts for a parameter set (all in the package units).

    A :class:`~elastocav.results.Result`: ``save``, ``elastocav.load``, ``summary()``.
    """

    kind = "elastocav.theory.DensityPrediction"
    model = "theory"
    UNITS: ClassVar[dict[str, str]] = {
        "n": "1/um^3",
        "L": "um",
        "t_bar": "s",
        "t_cav": "s",
        "t_final": "s",
        "V_final": "um^3",
        "R_final": "um",
        "R_final_approx": "um",
        "material_fraction": "1",
        "mean_distance": "um",
        "polydispersity": "1",
    }

    n: float
    """Density of cavitated droplets, 1/um^3."""
    L: float
    """Cell radius (3/(4 pi n))^(1/3), um."""
    t_bar: float
    """Time at which the constraint is evaluated, Eq. [bar_t], s."""
    t_cav: float
    """Time of the first cavitation, s."""
    t_final: float
    """End of the quench, s."""
    V_final: float
    """Volume of a cavitated droplet at t_final, Eq. [Droplet_long_term_growth], um^3."""
    R_final: float
    """Radius of a cavitated droplet at t_final, um."""
    R_final_approx: float
    """Radius from the paper's approximation V_final = delta_c/(n c_in), um."""
    material_fraction: float
    """Fraction of all droplet material (c0 per volume) inside cavitated droplets at t_final."""
    mean_distance: float
    """Mean distance between cavitated droplets 2 L (the SI's scale of g(r)), um."""
    threshold_limited: bool
    """True where n is the bound :func:`density_upper_bound` (depletion does not stop cavitation
    before the quench ends; every droplet whose threshold the quench reaches cavitates)."""
    polydispersity: float | None = None
    """std R / <R> of the cavitated droplets at t_final (None where the model predicts none: the SI
    theory; ``"free_growth"``: Eq. [A5p] of :mod:`elastocav.theory.absorber`)."""
    params: Parameters | None = None
    """The parameters of the prediction (None where built by hand)."""

    @classmethod
    def from_density(
        cls,
        params: Parameters,
        n: float,
        *,
        t_bar: float,
        t_cav: float,
        V_final: float,
        R_final: float,
        threshold_limited: bool,
        polydispersity: float | None = None,
    ) -> DensityPrediction:
        """A model's prediction from its n, times and final size; the rest follows from n:
        the cell radius L (4 pi L^3 / 3 = 1/n), the mean distance 2 L, the SI's approximate final
        radius (delta_c / (n c_in) per droplet) and the material fraction."""
        L = float(cell_radius(n))
        return cls(
            n=n,
            L=L,
            t_bar=t_bar,
            t_cav=t_cav,
            t_final=CoolingProtocol.from_parameters(params).t_final,
            V_final=V_final,
            R_final=R_final,
            R_final_approx=float(sphere_radius(params.delta_c / (n * params.c_in))),
            material_fraction=n * params.c_in * V_final / params.c0,
            mean_distance=2.0 * L,
            threshold_limited=threshold_limited,
            polydispersity=polydispersity,
            params=params,
        )

    def as_dict(self) -> dict[str, float | bool]:
        """The predicted quantities (not ``params``) as a plain dict; units in :attr:`UNITS`."""
        return {k: v for k, v in self.__dict__.items() if k != "params"}

    def _summary_quantities(self) -> dict[str, object]:
        return {"n": self.n, "R_mean": self.R_final, **self.as_dict()}


def predict_density(params: Parameters) -> DensityPrediction:
    """Density n of cavitated droplets and what follows from it: cell radius, times, final radius.

    Uses the linear quench with rate ``params.alpha`` for the density (as the SI does); with
    ``rate_changes`` the final volume follows the whole protocol and a warning is issued when
    t_bar falls after the first rate change.

    The theory follows ``params.material``: the SI self-consistency for thresholds spread over the
    droplets (Breakage); n = m for one growth threshold shared by all droplets (Neo-Hookean, see
    :mod:`elastocav.theory.neo_hookean`), where n is set at t_cav (reported as ``t_bar``).
    """
    n = solve_density(params)
    protocol = CoolingProtocol.from_parameters(params)
    t_cav = first_cavitation_time(params)
    tb = t_cav if has_common_threshold(params) else float(t_bar(n, params))
    v_final = float(growth_law_volume(protocol.t_final, n, params, t_cav=t_cav))
    # t_bar <= delta_c/alpha by the bound n <= n_thr (module docstring); a common threshold
    # (Neo-Hookean) lets every nucleated droplet grow: n = m, the bound
    limited = has_common_threshold(params) or n == density_upper_bound(params)
    if params.rate_changes and tb > params.rate_changes[0][0]:
        warnings.warn(
            f"t_bar = {tb:.4g} s is after the first rate change at {params.rate_changes[0][0]:.4g} s; "
            "the density uses alpha of the first segment only",
            stacklevel=2,
        )
    return DensityPrediction.from_density(
        params,
        n,
        t_bar=tb,
        t_cav=t_cav,
        V_final=v_final,
        R_final=float(sphere_radius(v_final)),
        threshold_limited=bool(limited),
    )
