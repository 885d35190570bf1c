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

**[A1] Excess at** :math:`\bar t`. At the SI time :math:`\bar t` (Eq. [bar_t]) an undepleted cell
holds the excess over the cavitated droplet's equilibrium
:math:`c_\mathrm{eq}(P_\infty) = p_\infty c_\mathrm{sat}`:

.. math:: s(\bar t) = c_0 - p_\infty c_\mathrm{sat}(\bar t)
   = c_0\left[1-\exp\left(-\frac{P_\mathrm{cav}^\mathrm{min}-P_\infty+\eta n/m}{c_\mathrm{in}k_BT}\right)\right]

**[A2] Absorber volume.** The absorber has taken the fraction :math:`\varphi` of the excess of its
cell (volume 1/n):

.. math:: V_\mathrm{abs}(n) = V_\mathrm{cav} + \varphi\,\frac{s(\bar t)}{n\,c_\mathrm{in}},
   \qquad R_\mathrm{abs} = \left(\frac{3V_\mathrm{abs}}{4\pi}\right)^{1/3}

**[A2g] Free-growth absorber** (model ``"free_growth"``, :func:`free_growth_volume`; no fitted
constant). The absorber is the mean droplet of the cell at :math:`\bar t`: the cell's droplets
cavitate uniformly in time over the window :math:`[t_\mathrm{cav}, \bar t]` (as n(t) of [A4]), and
each grows diffusion-limited in the undrained excess :math:`S(t) = c_0 - p_\infty c_\mathrm{sat}(t)`
(Eq. [radial_dynamics] with the far field undepleted: the 3D runs drain less than 15 % of the
excess during the window), :math:`R\,\dot R = D S(t)/c_\mathrm{in}`:

.. math:: V_\mathrm{abs}(n) = \int_0^1 \frac{4\pi}3\Bigl[R_\mathrm{cav}^2 + \frac{2D}{c_\mathrm{in}}
   \Bigl(s_\mathrm{gap}(1-x)w + p_\infty\alpha w^2\frac{1-x^2}2\Bigr)\Bigr]^{3/2}\mathrm dx,
   \qquad w = \bar t - t_\mathrm{cav},\quad s_\mathrm{gap} = c_0\bigl(1-e^{-(P_\mathrm{cav}^\mathrm{min}-P_\infty)/c_\mathrm{in}k_BT}\bigr)

(x: the fraction of the window elapsed at a droplet's cavitation). It replaces [A2]'s phi s(t_bar)/n:
the excess present at the first cavitation (the gap part s_gap) is taken up only as fast as
diffusion-limited growth allows, which [A2]'s fixed fraction of the whole excess overstates where
the gap dominates (``docs/beyond_si_theory.md``).

**[A3] Self-consistency.** The SI relation with :math:`R_\mathrm{cav} \to R_\mathrm{abs}(n)` in Eq.
[phi_of_r] (the profile's inner boundary and the lower end of the integral); roots, bounds and the
threshold-limited branch exactly as in :func:`~elastocav.theory.density.solve_density`.

**[A4] Final volume** (material balance at the end of the quench). The dilute phase holds
:math:`p_\infty[c_0-\Delta c + \langle\Delta\rangle]` (the steady profile of Eq. [phi_of_r] around
the final droplet, averaged over the cell, with the last rate of the protocol), the droplets that did
not cavitate hold their ramp volume at the final driving, the rest is in the n cavitated droplets:

.. math:: n\,c_\mathrm{in}\bar V = c_0 - p_\infty\bigl(c_0-\Delta c+\langle\Delta\rangle(\bar R)\bigr)
   - (m-n)\,c_\mathrm{in}\langle V_\mathrm{small}\rangle

**[A4u]** (model ``"free_growth"``) the same uptake without the cell's screening g (each droplet
a single sink of capacitance 4 pi D R in the mean excess; :func:`final_mean_volume`).

**[A5g]** (model ``"free_growth"``, several generations) every droplet grows as a single sink in the
same mean excess from its cavitation on; the mean radius is the generations' number-weighted mean
(:func:`generation_radii`), not the mean-volume radius of a multimodal distribution.

**[A5e] Environmental spread** (model ``"free_growth"``, :func:`generation_moments`). The
growth of R^2 after cavitation is the common :math:`G(t_i) = (2D/c_\mathrm{in})\int_{t_i}E\,\mathrm dt`
of [A5g] times a factor of the droplet's environment (neighbours, the volume it drains),
:math:`R_i^2 = R_\mathrm{cav}^2 + G(t_i)(1+\epsilon_i)`, epsilon_i independent of t_i with mean 0
and standard deviation :data:`ENVIRONMENTAL_SPREAD` (the one constant, fitted on the ensemble's fit
points); it leaves the radius at cavitation alone, so its share of std R/<R> falls as
1 - R_cav^2/R^2 where R_cav is a sizeable part of the final radius.

**[A5p] Polydispersity** (:func:`generation_spread`, :func:`predicted_polydispersity`): the
mixture of the generations (number fractions w_k of [A7]) with the first generation spread over its
cavitation window (t_i uniform, as in [A2g]: the spread of R^2 set by the cavitation times is
carried to t_final, every droplet growing in the same mean excess) and [A5e] on top,

.. math:: \sigma^2 = \frac{\sum_k w_k\langle R^2\rangle_k}{\bigl(\sum_k w_k\langle R\rangle_k\bigr)^2} - 1 .

[A5]'s mean radius keeps the constant :data:`POLYDISPERSITY` (the predicted sigma did not make R
better out of sample).

**[A6] Pre-cavitation lag** (:func:`kinetic_cavitation_time`). The softest droplet reaches
:math:`R_\mathrm{cav}` by diffusion-limited growth, later than the SI's quasi-static t_cav when the
ramp's relaxation time :math:`R_\mathrm{cav}(R_\mathrm{cav}-\ell)c_\mathrm{in}k_BT/(P_\mathrm{cav}^\mathrm{min}Dc_0)`
is comparable to t_cav; the uptake window of [A4] starts (and the cavitation ramp ends) that much
later. It does not enter n, which the self-consistency writes in the thresholds.

**Dimensionless form.** The SI relation depends on the groups
:math:`\Pi_\eta = \eta n/(m\,c_\mathrm{in}k_BT)` (how far up the threshold distribution the n-th
droplet sits), :math:`\Pi_\mathrm{gap} = (P_\mathrm{cav}^\mathrm{min}-P_\infty)/c_\mathrm{in}k_BT`,
:math:`\Pi_D = \alpha L^2/(D c_0)` (supply during one diffusion time over the cell, against the
concentration scale) and :math:`R/L`. The absorber enters only through

.. math:: \frac{R_\mathrm{abs}^3}{L^3} = \frac{R_\mathrm{cav}^3}{L^3} + \varphi\,\frac{s(\bar t)}{c_\mathrm{in}},

i.e. through one number :math:`\varphi`, a volume fraction of the cell's excess: :math:`\varphi = 0`
is the SI theory, :math:`\varphi = 1` an absorber that has taken all of it (the quasi-static limit,
which overshoots: the steady profile then holds more than the material left in the cell).
:math:`\varphi` is calibrated on the fit points of a 3D ensemble (:data:`ABSORBED_FRACTION`, where
its provenance is recorded); it also absorbs the effect of the random (gamma-distributed) cell
volumes, which one cell cannot represent.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from elastocav.geometry import cell_radius, sphere_radius, sphere_volume
from elastocav.materials import UnsupportedModelError
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.theory.density import (
    DensityPrediction,
    _Arrays,
    _residual,
    _solve_one,
    _sweep,
    check_cavitation_possible,
    density_upper_bound,
    first_cavitation_time,
    t_bar,
)
from elastocav.theory.neo_hookean import common_threshold_density, has_common_threshold

__all__ = [
    "ABSORBED_FRACTION",
    "ABSORBER_CLOSURES",
    "ENVIRONMENTAL_SPREAD",
    "POLYDISPERSITY",
    "absorber_radius",
    "absorber_residual",
    "cell_screening",
    "excess_at_t_bar",
    "final_mean_volume",
    "free_growth_residual",
    "free_growth_volume",
    "generation_densities",
    "generation_moments",
    "generation_radii",
    "generation_spread",
    "kinetic_cavitation_time",
    "mean_radius",
    "predict_density_absorber",
    "predict_density_free_growth",
    "predicted_polydispersity",
    "prediction_at_densities",
    "solve_density_absorber",
    "solve_density_absorber_many",
]

#: phi of Eq. [A2]: the fraction of its cell's excess s(t_bar) that the first droplet has absorbed
#: when the constraint binds. Fitted (least squares of log n_model/n_3D weighted by the 3D standard
#: errors) on the 16 single-rate Breakage FIT points of the 3D reference ensemble in periodic boxes
#: with batch 6's seeds (every point at se of n <= 5.2 %, file of 2026-12-22 17:52 UTC): 0.2098 +-
#: 0.0133, by ``python bench/absorber_fit.py --ensemble elastocav/data/reference_ensemble.json``
#: (docs/beyond_si_theory.md). History: 0.2 chosen before any 3D run on the design; 0.182 +- 0.019
#: on the no-flux boxes of batch 1 (whose walls raise n by 0-20 %, docs/reference_ensemble.md);
#: 0.241 +- 0.026 on batch 4's periodic boxes (four seeds per fit point); each refitted by the rule
#: written before the batch's results were seen (adopt iff the refit is more than 2 fit se from
#: the old value: 2.3 se at batch 4, 2.35 se at batch 6).
ABSORBED_FRACTION = 0.210

#: Polydispersity sigma = std R / mean R of the cavitated droplets, used for the mean radius
#: <R> = V^(1/3) (1 - sigma^2) of Eq. [A5] (a 0.6 % correction). Measured: median of the 16
#: Breakage FIT points of the 3D reference ensemble in periodic boxes (batch 4, 2026-12-22),
#: 0.076 (range 0.049-0.238); the 1 mm box's interior has 0.076 on the Fig. 3 set
#: (bench/bench_validation.md). Was 0.114, the median of the no-flux boxes, whose walls inflate
#: the spread (droplets near a wall end smaller); replaced by the rule written before batch 4's
#: results were seen (adopt iff the median moves by more than 0.01).
POLYDISPERSITY = 0.076

#: s_env of Eq. [A5e]: the relative standard deviation of a droplet's growth of R^2 after its
#: cavitation about the common (2D/c_in) int E dt of [A5g] -- the part of the spread that the
#: cavitation times leave unexplained (the droplets' environment: neighbours, the volume each
#: drains), independent of the cavitation time. Fitted (least squares of log sigma_model/sigma_3D,
#: each weighted by the 3D standard error of sigma) on the 20 FIT points of the 3D reference
#: ensemble in periodic boxes (every kind; batch 4, file of 2026-12-22 04:50 UTC), never on a
#: test point: 0.158 +- 0.006 (chi^2/dof 7.9: the points scatter beyond their errors);
#: ``python bench/polydispersity.py`` (bench/polydispersity.md, docs/beyond_si_theory.md; it
#: prints the refit on a new ensemble file: refit here when the fit points change). Was 0.224
#: on the no-flux boxes (walls inflate the spread); replaced by the rule written before batch 4's
#: results were seen (adopt iff more than 2 fit se away: 10.7 se). Its
#: form in dimensionless groups: a relative spread of the uptake, a function of the volume
#: fraction of the droplets (R/L, 0.21-0.25 at the end of every design point but br03 and the
#: triple quench) and so a constant over the design.
ENVIRONMENTAL_SPREAD = 0.158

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
    # (_residual broadcasts R_cav with n itself)
    grown = dataclasses.replace(a, R_cav=absorber_radius(n, a, c_in, phi))
    return _residual(n, grown, linear_distribution)


#: Gauss-Legendre nodes and weights on [0, 1] for the mean over cavitation times of Eq. [A2g].
#: 32 nodes: the integrand's branch point (R^2 -> 0) lies just beyond x = 1 when the growth in the
#: window is much larger than R_cav^2; on the 34 Breakage points of the reference ensemble n
#: changes by < 3e-12 relative from 32 to 256 nodes (16 nodes: 4e-9;
#: tests/theory/test_absorber_free_growth.py checks 32 against 128).
_GROWTH_X, _GROWTH_W = np.polynomial.legendre.leggauss(32)
_GROWTH_X, _GROWTH_W = 0.5 * (_GROWTH_X + 1.0), 0.5 * _GROWTH_W
_GROWTH_X_LIST, _GROWTH_W_LIST = _GROWTH_X.tolist(), _GROWTH_W.tolist()


def _growth_terms(n, a: _Arrays, c_in):
    """(R_cav^2, 2 D s_gap w / c_in, D p_inf alpha w^2 / c_in) of Eq. [A2g], elementwise."""
    kT = a.c_in_kT
    # w = t_bar - t_cav (Eqs. [bar_t] at n and at n = 0), free of cancellation for small eta n/m
    w = -a.c0 / a.alpha * np.exp(-a.P_cav_min / kT) * np.expm1(-a.eta_over_m * n / kT)
    s_gap = -a.c0 * np.expm1(-(a.P_cav_min - a.P_inf) / kT)
    ramp = np.exp(a.P_inf / kT) * a.alpha  # dS/dt = p_inf alpha
    return a.R_cav**2, 2.0 * a.D * s_gap * w / c_in, a.D * ramp * w**2 / c_in


def free_growth_volume(n, a: _Arrays, c_in: float = 1.0):
    r"""V_abs(n) of Eq. [A2g] in um^3: the mean volume at t_bar of the cell's droplets, cavitated
    uniformly over [t_cav, t_bar] and each grown diffusion-limited in the undrained excess S(t).

    With :math:`R_x^2 = R_\mathrm{cav}^2 + b(1-x) + q(1-x^2)` (``_growth_terms``: b from the gap
    excess, q from the ramp of S) the mean over x of :math:`\frac{4\pi}3R_x^3` by 32-node
    Gauss-Legendre quadrature. Elementwise in n and the arrays of ``a``; one point in float
    arithmetic (the root finder calls it about ten times per solve).
    """
    if np.size(n) == 1 and all(np.size(getattr(a, f)) == 1 for f in _Arrays.__annotations__):
        r2, b, q = (float(np.ravel(v)[0]) for v in _growth_terms(float(np.ravel(n)[0]), a, c_in))
        total = 0.0
        for x, wgt in zip(_GROWTH_X_LIST, _GROWTH_W_LIST, strict=True):
            total += wgt * (r2 + b * (1.0 - x) + q * (1.0 - x * x)) ** 1.5
        shape = np.broadcast_shapes(
            np.shape(n), *(np.shape(getattr(a, f)) for f in _Arrays.__annotations__)
        )
        return np.full(shape, 4.0 * math.pi / 3.0 * total)
    r2, b, q = (
        np.asarray(v)[..., None] for v in _growth_terms(np.asarray(n, dtype=float), a, c_in)
    )
    x = _GROWTH_X
    return (
        4.0
        * math.pi
        / 3.0
        * np.sum(_GROWTH_W * (r2 + b * (1.0 - x) + q * (1.0 - x * x)) ** 1.5, axis=-1)
    )


def free_growth_residual(n, a: _Arrays, linear_distribution: bool = False, *, c_in=1.0):
    """G(n) of Eq. [A3] with the free-growth absorber of Eq. [A2g] in place of R_cav."""
    n = np.asarray(n, dtype=float)
    grown = dataclasses.replace(a, R_cav=sphere_radius(free_growth_volume(n, a, c_in)))
    return _residual(n, grown, linear_distribution)


#: The closures of the absorber's volume: ``"fraction"`` Eq. [A2] (model ``"absorber"``, one
#: fitted constant phi), ``"free_growth"`` Eq. [A2g] (model ``"free_growth"``, none).
ABSORBER_CLOSURES = ("fraction", "free_growth")


def _residual_for(params: Parameters, phi: float, absorber: str = "fraction"):
    if absorber == "fraction":
        return functools.partial(absorber_residual, c_in=params.c_in, phi=phi)
    if absorber == "free_growth":
        return functools.partial(free_growth_residual, c_in=params.c_in)
    raise ValueError(
        f"parameter absorber={absorber!r} outside the allowed range: one of {ABSORBER_CLOSURES}"
    )


def solve_density_absorber(
    params: Parameters, *, phi: float = ABSORBED_FRACTION, absorber: str = "fraction"
) -> float:
    """Density n (1/um^3) of cavitated droplets from Eq. [A3] (one parameter point).

    ``absorber``: the closure of the absorber's volume (:data:`ABSORBER_CLOSURES`): Eq. [A2]
    with the fraction ``phi`` (default), or the free growth of Eq. [A2g] (``phi`` unused).
    A law with one growth threshold for all droplets (Neo-Hookean) gives n = m, as the SI theory
    (every nucleated droplet grows; the 3D solver agrees). Raises
    :class:`~elastocav.theory.NoCavitationError` when no droplet reaches its threshold.
    """
    residual = _residual_for(params, phi, absorber)
    params.material.require("theory")
    if has_common_threshold(params):
        check_cavitation_possible(params)
        return common_threshold_density(params)
    check_cavitation_possible(params)
    return _solve_one(params, False, True, residual)


def solve_density_absorber_many(
    params: Parameters, *, phi: float = ABSORBED_FRACTION, absorber: str = "fraction", **arrays
) -> np.ndarray:
    """Vectorised :func:`solve_density_absorber`, like :func:`~elastocav.theory.solve_density_many`.

    ``phi`` may be an array too (broadcast with the parameter arrays is not done for it: pass a
    scalar). ``absorber`` as in :func:`solve_density_absorber`. Points where no droplet cavitates
    give 0.0.
    """
    residual = _residual_for(params, phi, absorber)
    params.material.require("theory")
    if has_common_threshold(params):
        raise UnsupportedModelError(
            f"parameter pressure_law={params.material.name!r}: the absorber model sweeps the SI "
            "self-consistency; this law has one growth threshold and n = m"
        )
    return _sweep(params, arrays, False, True, residual)


def generation_densities(
    params: Parameters,
    *,
    phi: float = ABSORBED_FRACTION,
    absorber: str = "fraction",
    screened: bool = True,
) -> tuple:
    r"""Cumulative densities N_1 <= N_2 <= ... (1/um^3) after each rate increase, Eq. [A7].

    N_1 is Eq. [A3] with the first rate. When the rate rises to :math:`\alpha_k` at
    :math:`t_k`, the steady profile of Eq. [phi_of_r] steepens around the droplets already there:
    its excess at the cell wall, :math:`\alpha_k L^3/(3DR)`, may exceed thresholds again (SI
    "Temperature protocol changes"). As in Eq. [A2], the absorber the profile sees has the volume
    :math:`V_\mathrm{cav} + \varphi\,(V_{k-1}(t_k) - V_\mathrm{cav})` (V_{k-1}(t_k): the droplets'
    mean volume at the switch, Eq. [A4]; the same phi, no new constant). N_k is the root of the SI
    relation with :math:`\alpha \to \alpha_k` and that absorber, if above N_{k-1} (a new
    generation); rate decreases and switches after the end of the quench add none. (With the full
    volume V_{k-1} no second generation appears on the Fig. 5 set, where the 3D solver finds one.)
    ``absorber`` picks the closure of N_1 (:func:`solve_density_absorber`); the later
    generations use [A7] with ``phi`` for either, V_{k-1} from :func:`final_mean_volume` with
    ``screened``.
    """
    densities = [solve_density_absorber(params, phi=phi, absorber=absorber)]
    if has_common_threshold(params) or not params.rate_changes:
        return tuple(densities)
    for t_k, alpha_k in _rate_increases(params):
        # the absorber the steeper profile sees: as in Eq. [A2], V_cav plus the fraction phi of
        # what the droplets have taken up (their mean volume at t_k, Eq. [A4])
        v_cav = float(sphere_volume(params.R_cav))
        V_prev = final_mean_volume(densities[-1], params, until=t_k, screened=screened)
        R_prev = float(sphere_radius(v_cav + phi * max(V_prev - v_cav, 0.0)))

        def residual(n, a, linear_distribution=False, alpha_k=alpha_k, R_prev=R_prev):
            # (_residual broadcasts alpha and R_cav with n itself)
            steeper = dataclasses.replace(a, alpha=alpha_k, R_cav=np.maximum(R_prev, a.R_cav))
            return _residual(np.asarray(n, dtype=float), steeper, linear_distribution)

        n_k = _solve_one(params, False, True, residual)
        densities.append(max(densities[-1], n_k))
    return tuple(densities)


def _rate_increases(params: Parameters) -> list:
    """(t_k, alpha_k) of the rate changes that can start a generation ([A7]): increases above every
    earlier rate, before the end of the quench."""
    t_end = CoolingProtocol.from_parameters(params).t_final
    out, alpha_max = [], params.alpha
    for t_k, alpha_k in params.rate_changes:
        if t_k < t_end and alpha_k > alpha_max:
            alpha_max = alpha_k
            out.append((t_k, alpha_k))
    return out


def _generation_uptake(params: Parameters, densities, steps: int):
    """The common excess of Eq. [A5g]: ``(growth, t_cav, t_full, starts)``.

    ``growth(t_i)``: (2D/c_in) int_{t_i}^{t_final} E dt (um^2, elementwise), the growth of R^2 of
    a droplet cavitated at t_i, from the uptake of Eq. [A4u] with the sinks of the generations;
    t_cav and t_full the ends of the first generation's window (shifted by [A6]'s lag; one
    growth threshold for all droplets: t_full = t_cav), ``starts`` the rate increases t_k of
    the later generations (:func:`generation_radii` documents the integration).
    """
    protocol = CoolingProtocol.from_parameters(params)
    c_in, kT, D = params.c_in, params.c_in_kT, params.D
    p_inf = math.exp(params.material.cavitated_pressure() / kT)
    v_cav = float(sphere_volume(params.R_cav))
    t_end = protocol.t_final
    t_si = _first_cavitation_time(params)
    delay = kinetic_cavitation_time(params) - t_si
    t_cav = min(t_si + delay, t_end)
    if has_common_threshold(params):
        t_full = t_cav
    else:
        t_full = min(float(t_bar(densities[0], params)) + delay, t_end)
    starts = [t for t, _ in _rate_increases(params)][: len(densities) - 1]
    times = np.linspace(t_cav, t_end, steps + 1)
    h = (t_end - t_cav) / steps
    supply = (params.c0 - p_inf * np.asarray(protocol.c_sat(times), dtype=float)).tolist()

    # the sinks' density at each step's midpoint: the first generation's ramp over its window,
    # then each later generation's from its start
    t_mid = t_cav + (np.arange(steps) + 0.5) * h
    ramp = np.minimum(1.0, (t_mid - t_cav) / (t_full - t_cav)) if t_full > t_cav else 1.0
    sinks = np.full(steps, densities[0]) * ramp
    for t_k, n_k in zip(starts, densities[1:], strict=True):
        sinks[t_mid >= t_k] = n_k
    sinks = np.maximum(sinks, 1e-300).tolist()

    A, excess = 0.0, [supply[0]]
    for i in range(steps):
        n = sinks[i]
        R = (3.0 * (v_cav + A / (n * c_in)) / (4.0 * math.pi)) ** (1.0 / 3.0)
        lam = 4.0 * math.pi * D * R * n
        S0, S1 = supply[i] - n * c_in * v_cav, supply[i + 1] - n * c_in * v_cav
        lag = (S1 - S0) / (h * lam)
        A = max(S1 - lag + (A - S0 + lag) * math.exp(-lam * h), 0.0)
        excess.append(max(S1 - A, 0.0))
    E = np.asarray(excess)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (E[1:] + E[:-1]) * h)])

    def growth(t_i):
        return 2.0 * D / c_in * (integral[-1] - np.interp(t_i, times, integral))

    return growth, t_cav, t_full, starts


#: Gauss-Hermite nodes and weights (probabilists', normalised to sum 1) for the mean over the
#: environmental factor 1 + epsilon of Eq. [A5e], epsilon ~ N(0, s^2): with 24 nodes <R> is
#: within 1e-7 relative of adaptive quadrature at s = 0.224 (12 nodes: 4e-7; the square root's
#: branch point lies just below epsilon = -1), sigma = sqrt(<R^2>/<R>^2 - 1) within ~1e-5
#: (the error of <R> times 2/sigma^2; tests/theory/test_polydispersity.py).
_GH_X, _GH_W = np.polynomial.hermite_e.hermegauss(24)
_GH_W = _GH_W / _GH_W.sum()


def generation_moments(
    params: Parameters, densities, *, growth_spread: float = 0.0, steps: int = 200
) -> tuple:
    r"""(<R>, <R^2>) (um, um^2) of each generation's droplets at the end of the protocol, Eq. [A5e].

    Generation k >= 2 cavitates at its rate increase t_k, the first over its window, t_i uniform
    on [t_cav, t_bar] (16-node Gauss-Legendre); every droplet's R^2 grows by the common
    G(t_i) = (2D/c_in) int_{t_i} E dt of [A5g], times an environmental factor:

    .. math:: R_i^2 = R_\mathrm{cav}^2 + G(t_i)\,(1 + \epsilon_i),

    epsilon_i independent of t_i, of mean 0 and standard deviation ``growth_spread`` (normal, by
    24-node Gauss-Hermite; 1 + epsilon clipped at 0). ``growth_spread = 0``: the radii of
    :func:`generation_radii`. Uptake as there.
    """
    return _moments(_generation_uptake(params, densities, steps), params.R_cav, growth_spread)


def _moments(uptake, R_cav: float, growth_spread: float) -> tuple:
    """:func:`generation_moments` from the uptake of :func:`_generation_uptake` (computed once
    where several spreads are wanted)."""
    growth, t_cav, t_full, starts = uptake
    factor = np.maximum(1.0 + growth_spread * _GH_X, 0.0)

    def moments(G, weights):
        R = np.sqrt(R_cav**2 + np.multiply.outer(G, factor))
        w = np.multiply.outer(weights, _GH_W)
        return float(np.sum(w * R)), float(np.sum(w * R**2))

    first = moments(growth(t_cav + (t_full - t_cav) * 0.5 * (_GL16_X + 1.0)), 0.5 * _GL16_W)
    return (first, *(moments(growth(np.array([t_k])), np.ones(1)) for t_k in starts))


def generation_radii(params: Parameters, densities, *, steps: int = 200) -> tuple:
    r"""Radii (um) at the end of the protocol of the droplets of each generation, Eq. [A5g].

    The uptake of Eq. [A4u] (single sinks) with the density of sinks n(t) of the generations:
    N_1 rising linearly over [t_cav, t_bar] (shifted by [A6]'s lag, as in [A4]), N_k from the rate
    increase t_k that started generation k on. Every cavitated droplet, whenever it cavitated,
    grows as a single sink in the same mean excess E(t) = S(t) - A(t):
    :math:`R\,\dot R = D E(t)/c_\mathrm{in}`, so

    .. math:: R_i^2(t_\mathrm{final}) = R_\mathrm{cav}^2 + \frac{2D}{c_\mathrm{in}}\int_{t_i}^{t_\mathrm{final}} E\,\mathrm dt

    with t_i = t_k for generation k >= 2 and, for the first, the mean of R over t_i uniform in the
    window (16-node Gauss-Legendre). E on ``steps`` exact exponential steps, its integral by the
    trapezoidal rule (200 steps: within 0.3 % of 3200 steps on the protocols of the ensemble and
    the presets; first order, the rate increases fall between grid points). ``densities``:
    :func:`generation_densities`. Breakage laws.
    """
    return tuple(mean for mean, _ in generation_moments(params, densities, steps=steps))


def generation_spread(weights, moments) -> float:
    r"""sigma = std R/<R> of the mixture of generations, Eq. [A5p].

    ``weights``: the number fractions w_k of the generations (sum 1), ``moments``: their
    (<R>_k, <R^2>_k) (:func:`generation_moments`, with or without [A5e]'s environmental spread).
    Over the mixture

    .. math:: \sigma^2 = \frac{\sum_k w_k\langle R^2\rangle_k}{\bigl(\sum_k w_k\langle R\rangle_k\bigr)^2} - 1 :

    the first generation's spread over its window (every droplet grows in the same mean excess,
    so the spread of R^2 set by the cavitation times is carried over to t_final,
    R_i^2 = R_x^2 + (2D/c_in) int E dt), the later ones' radii apart. One generation with a
    window of zero length and no environmental spread: 0.
    """
    m1 = sum(w * m[0] for w, m in zip(weights, moments, strict=True))
    m2 = sum(w * m[1] for w, m in zip(weights, moments, strict=True))
    return math.sqrt(max(m2 / (m1 * m1) - 1.0, 0.0))


def predicted_polydispersity(
    params: Parameters, densities, *, growth_spread: float = ENVIRONMENTAL_SPREAD
) -> float:
    """std R/<R> of the cavitated droplets at t_final, Eqs. [A5e]-[A5p] (model ``"free_growth"``).

    The mixture of the generations (:func:`generation_spread`) of
    :func:`generation_moments` with the environmental spread ``growth_spread`` of their growth.
    ``densities``: the cumulative densities of the generations (:func:`generation_densities`).
    One growth threshold for all droplets (Neo-Hookean): every droplet cavitates at t_cav, no
    window, only the environmental part.
    """
    weights = (np.diff(np.r_[0.0, densities]) / densities[-1]).tolist()
    moments = generation_moments(params, densities, growth_spread=growth_spread)
    return generation_spread(weights, moments)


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


def cell_screening(R, L):
    """g(R/L) of Eq. [A4]: mean excess of the steady cell profile over the single-sink value.

    In the steady state of Eq. [phi_of_r] the droplet takes up the whole supply alpha v of its cell
    (v = 4 pi L^3/3) and the cell's mean excess is g alpha v/(4 pi D R); g -> 1 for R << L.
    """
    # <Delta> with alpha = D = 1 (k = 1/6; g depends on neither) over the single-sink value
    # v/(4 pi R) = L^3/(3 R); plain arithmetic, for floats in the uptake loop and for arrays
    return _mean_depletion(R, L, 1.0 / 6.0) * 3.0 * R / L**3


def _absorbed(S, n, D, c_in, v_cav, L, t_cav, t_full, t_end, screened=True) -> float:
    """A(t_end) of Eq. [A4]: exact exponential steps for the excess S on a uniform time grid.

    Plain floats (a scalar loop of ``len(S) - 1`` steps; numpy's per-call overhead would dominate),
    with :func:`cell_screening` written out in the loop on the cell's precomputed powers of L
    (the same arithmetic, operation by operation). ``screened=False``: g = 1 (Eq. [A4u]).
    """
    steps = len(S) - 1
    S = [float(x) for x in S]
    h = (t_end - t_cav) / steps
    exp, four_pi, third, R_max = math.exp, 4.0 * math.pi, 1.0 / 3.0, 0.999 * L
    sink = 4.0 * math.pi * D
    L2, L3, L5 = L**2, L**3, L**5
    screen = 3.0 * (1.0 / 6.0) / L**3  # _mean_depletion's prefactor, k = 1/6
    ramped = t_full > t_cav
    A = 0.0
    for i in range(steps):
        t_mid = t_cav + (i + 0.5) * h
        ramp = min(1.0, (t_mid - t_cav) / (t_full - t_cav)) if ramped else 1.0
        n_now = max(n * ramp, 1e-300)
        R = min((3.0 * (v_cav + A / (n_now * c_in)) / four_pi) ** third, R_max)
        R2, R3 = R**2, R**3
        if screened:
            g = (
                screen
                * (
                    R2 * (L3 - R3) / 3.0
                    - (L5 - R**5) / 5.0
                    + 2.0 * L3 * ((L3 - R3) / (3.0 * R) - (L2 - R2) / 2.0)
                )
                * 3.0
                * R
                / L3
            )  # cell_screening(R, L)
            lam = sink * R * n_now / g
        else:
            lam = sink * R * n_now
        # exact step of A' = lam (S - A) with S linear: A -> S - S'/lam + (A - S + S'/lam) e^(-lam h)
        lag = (S[i + 1] - S[i]) / (h * lam)
        A = max(S[i + 1] - lag + (A - S[i] + lag) * exp(-lam * h), 0.0)
    return A


def kinetic_cavitation_time(params: Parameters, *, steps: int = 400) -> float:
    r"""Time (s) at which the softest droplet reaches R_cav growing by diffusion, Eq. [A6].

    The SI's t_cav assumes the droplet follows its ramp quasi-statically. It grows by diffusion,
    :math:`R\,\dot R = (D/c_\mathrm{in})(c - c_\mathrm{eq}) \approx a\,(g(t) - P(R))` with
    :math:`a = D c_0/(c_\mathrm{in}k_BT)` and the undepleted driving
    :math:`g = c_\mathrm{in}k_BT\log(c_0/c_\mathrm{sat}(t))`, from R = ell at t = 0 (the paper's
    initial condition), and lags its ramp when the relaxation time
    :math:`R_\mathrm{cav}(R_\mathrm{cav}-\ell)c_\mathrm{in}k_BT/(P_\mathrm{cav}^\mathrm{min}D c_0)`
    is comparable to t_cav (fast quenches, slow diffusion, large R_cav). Implicit Euler on the
    Breakage ramp (a quadratic per step). Laws without a ramp (Neo-Hookean): :func:`first_cavitation_time`.
    Cached per parameter set (the model asks for it once per uptake window).
    """
    return _kinetic_cavitation_time(params, steps)


@functools.lru_cache(maxsize=1024)
def _kinetic_cavitation_time(params: Parameters, steps: int) -> float:
    t_cav = _first_cavitation_time(params)
    if has_common_threshold(params):
        return t_cav
    protocol = CoolingProtocol.from_parameters(params)
    kT = params.c_in_kT
    a = params.D * params.c0 / (kT * params.c_in)
    b = params.material.growth_thresholds().low / (params.R_cav - params.ell)
    t_end = protocol.t_final
    # step: a fraction of t_cav plus the free-growth time sqrt((R_cav^2 - ell^2) c_in/(D alpha)),
    # which bounds the lag from above (about 200-400 steps to reach R_cav)
    t_free = math.sqrt((params.R_cav**2 - params.ell**2) * params.c_in / (params.D * params.alpha))
    h = 2.0 * min(t_cav + t_free, t_end) / steps
    R, t = params.ell, 0.0
    log, sqrt, c0, ell, R_cav = math.log, math.sqrt, params.c0, params.ell, params.R_cav
    while t < t_end:
        # the next steps' times t + h + h + ... (accumulated one by one, as a loop would) and
        # their c_sat in one call
        times = np.minimum(np.add.accumulate(np.r_[t, np.full(steps, h)])[1:], t_end)
        for t, c_sat in zip(times.tolist(), protocol.c_sat(times).tolist(), strict=True):
            g = kT * log(c0 / c_sat)
            # R (R - R_old)/h = a (g - b (R - ell)) solved for R (the positive root)
            B = h * a * b - R
            R = 0.5 * (-B + sqrt(B * B + 4.0 * h * a * (g + b * ell)))
            if R >= R_cav:
                return t
            if t >= t_end:
                break
    return t_end


@functools.lru_cache(maxsize=1024)
def _first_cavitation_time(params: Parameters) -> float:
    """:func:`~elastocav.theory.density.first_cavitation_time`, cached per parameter set."""
    return first_cavitation_time(params)


def final_mean_volume(
    n: float,
    params: Parameters,
    *,
    steps: int = 100,
    until: float | None = None,
    screened: bool = True,
) -> float:
    r"""Mean volume (um^3) of a cavitated droplet at the end of the protocol, Eqs. [A4]-[A5].

    [A4] The cavitated droplets (density n(t), rising linearly from 0 at t_cav to n at t_bar) take
    up the excess of their cells as sinks of capacitance 4 pi D R (screened by the cell, g(R/L) of
    :func:`cell_screening`), with the excess above c_eq of a cavitated droplet,
    :math:`S(t) = c_0 - p_\infty c_\mathrm{sat}(t)` less what the nucleated droplets hold:

    .. math:: \frac{\mathrm dA}{\mathrm dt} = \lambda(t)\,\bigl(S(t) - A\bigr),
       \qquad \lambda = \frac{4\pi D R(t)\, n(t)}{g(R/L)}

    (A: absorbed material per volume; at late times A lags S by the steady cell profile's mean
    excess S'/lambda, the <Delta> of Eq. [phi_of_r]; early, and for fast quenches with slow
    diffusion, the lag is the transient). Integrated exactly for S linear and lambda constant on
    each of ``steps`` steps of the protocol's c_sat.

    [A5] :math:`\bar V = V_\mathrm{cav} + A(t_\mathrm{final})/(n c_\mathrm{in})`; the mean
    radius is :math:`\langle R\rangle = (3\bar V/4\pi)^{1/3}(1-\sigma^2)` (:func:`mean_radius`).

    The droplets that did not cavitate hold their ramp volume at the final driving
    (:func:`_mean_small_volume`, Breakage) and that material is not available. ``until``: the
    mean volume at that time instead of the end of the protocol.

    **[A4u]** ``screened=False`` (model ``"free_growth"``): the bare capacitance, g = 1,
    :math:`\lambda = 4\pi D R(t) n(t)`: each droplet takes up the mean excess as a single sink. The
    screening 1/g is a property of the steady profile in a regular cell with a no-flux wall at L;
    while the diffusion field has not crossed the cell (D t_final/L^2 of order 1-10: fast quenches,
    slow diffusion) the droplet sees the undepleted far field, and in the 3D runs the dilute
    excess at the end is the single-sink lag, not the cell's (``docs/beyond_si_theory.md``).
    """
    protocol = CoolingProtocol.from_parameters(params)
    c_in, kT = params.c_in, params.c_in_kT
    P_cav = params.material.cavitated_pressure()
    p_inf = math.exp(P_cav / kT)
    L = float(cell_radius(n))
    v_cav = float(sphere_volume(params.R_cav))
    # the SI times shifted by the diffusive lag of the pre-cavitation growth, Eq. [A6]
    t_end = protocol.t_final if until is None else min(until, protocol.t_final)
    t_si = _first_cavitation_time(params)
    delay = kinetic_cavitation_time(params) - t_si
    t_cav = min(t_si + delay, t_end)
    common = has_common_threshold(params)
    t_full = t_cav if common else min(float(t_bar(n, params)) + delay, t_end)
    c_sat = np.asarray(protocol.c_sat(np.linspace(t_cav, t_end, steps + 1)), dtype=float)
    raw = params.c0 - p_inf * c_sat - n * c_in * v_cav  # S(t) before the nucleated droplets' share
    # the share of the droplets that did not cavitate depends on the final driving, which depends
    # on A: iterate, starting from the steady profile's mean excess (the share is a small part)
    alpha_last = params.rate_changes[-1][1] if params.rate_changes else params.alpha
    R_guess = min(float(sphere_radius(params.delta_c / (n * c_in))), L)
    excess = float(_mean_depletion(R_guess, L, alpha_last / (6.0 * params.D)))
    A = 0.0
    for _ in range(1 if common else 3):
        small = 0.0
        if not common:
            g_final = P_cav + kT * math.log1p(excess / (p_inf * (params.c0 - params.delta_c)))
            small = max(params.m - n, 0.0) * c_in * _mean_small_volume(params, n, g_final)
        A = _absorbed(raw - small, n, params.D, c_in, v_cav, L, t_cav, t_full, t_end, screened)
        excess = max(raw[-1] - small - A, 0.0)
    return v_cav + max(A, 0.0) / (n * c_in)


def mean_radius(V_mean, polydispersity: float = POLYDISPERSITY):
    """<R> of droplets with mean volume V_mean (um^3) and std R/<R> = polydispersity, Eq. [A5].

    With R = <R>(1 + e), <e^2> = sigma^2: <V> = (4 pi/3) <R>^3 (1 + 3 sigma^2) to second order,
    so <R> = (3 <V>/4 pi)^(1/3) (1 - sigma^2).
    """
    return sphere_radius(V_mean) * (1.0 - polydispersity**2)


def predict_density_absorber(
    params: Parameters,
    *,
    phi: float = ABSORBED_FRACTION,
    absorber: str = "fraction",
    screened: bool = True,
    spread: bool = False,
) -> DensityPrediction:
    """The absorber model's prediction: n (Eq. [A3]), final radius (Eq. [A4]) and the SI's times.

    ``R_final`` is the mean radius of Eq. [A5]; ``V_final`` the mean volume of Eq. [A4];
    ``t_bar`` the SI time of Eq. [bar_t] at this n (where the constraint is evaluated).
    ``absorber``: the closure of the absorber's volume (:data:`ABSORBER_CLOSURES`);
    ``screened``: the uptake of Eq. [A4] with the cell screening g (default) or without ([A4u]).
    ``polydispersity``: with ``spread`` the prediction of Eqs. [A5e]-[A5p]
    (:func:`predicted_polydispersity`), else the constant :data:`POLYDISPERSITY` that [A5]
    assumes. [A5]'s mean radius uses the constant either way (the predicted spread did not make
    R better out of sample: docs/beyond_si_theory.md).
    """
    densities = generation_densities(params, phi=phi, absorber=absorber, screened=screened)
    return prediction_at_densities(params, densities, screened=screened, spread=spread)


def prediction_at_densities(
    params: Parameters,
    densities,
    *,
    screened: bool = False,
    spread: bool = True,
    upper_bound: float | None = None,
) -> DensityPrediction:
    """The prediction that follows from the densities of a protocol's generations (cumulative,
    1/um^3; one entry for a single rate): the final radius of Eqs. [A4]/[A4u] ([A5g] for several
    generations), the SI's times at the final n and the polydispersity (``spread``: Eqs.
    [A5e]-[A5p], else the constant of [A5]). ``screened`` as in :func:`predict_density_absorber`.
    Shared by the models that find n by other means (``"cell"``, :mod:`elastocav.reduced.calibrated`).
    ``upper_bound``: :func:`~elastocav.theory.density.density_upper_bound` of ``params``, if the
    caller has it (it decides ``threshold_limited``; default computed here).
    """
    densities = [float(x) for x in densities]
    n = densities[-1]
    t_cav = _first_cavitation_time(params)
    tb = t_cav if has_common_threshold(params) else float(t_bar(n, params))
    sigma = POLYDISPERSITY
    if not screened and n > densities[0]:
        # several generations ([A5g]): the number-weighted mean of their radii, not the
        # mean-volume radius of a multimodal distribution
        weights = np.diff(np.r_[0.0, densities]) / n
        uptake = _generation_uptake(params, densities, 200)  # generation_radii's default steps
        radii = np.asarray([mean for mean, _ in _moments(uptake, params.R_cav, 0.0)])
        r_final = float(np.sum(weights * radii) * (1.0 - POLYDISPERSITY**2))
        v_final = float(np.sum(weights * sphere_volume(radii)))
        if spread:
            moments = _moments(uptake, params.R_cav, ENVIRONMENTAL_SPREAD)
            sigma = generation_spread(weights.tolist(), moments)
    else:
        v_final = final_mean_volume(n, params, screened=screened)
        r_final = float(mean_radius(v_final, POLYDISPERSITY))  # the constant read at call time
        if spread:
            sigma = predicted_polydispersity(params, densities)
    common = has_common_threshold(params)
    if not common and upper_bound is None:
        upper_bound = density_upper_bound(params)
    limited = common or n >= upper_bound * (1 - 1e-12)
    return DensityPrediction.from_density(
        params,
        n,
        t_bar=tb,
        t_cav=t_cav,
        V_final=v_final,
        R_final=r_final,
        threshold_limited=bool(limited),
        polydispersity=float(sigma),
    )


def predict_density_free_growth(params: Parameters) -> DensityPrediction:
    """Model ``"free_growth"``: :func:`predict_density_absorber` with the free-growth absorber of
    Eq. [A2g], the unscreened uptake of Eq. [A4u] (no fitted constant in n or in the uptake;
    [A5]'s constant polydispersity in the mean radius and [A7]'s phi as for ``"absorber"``) and
    the polydispersity predicted by Eqs. [A5e]-[A5p] (one constant, the environmental spread
    :data:`ENVIRONMENTAL_SPREAD`, fitted on the ensemble's fit points)."""
    return predict_density_absorber(params, absorber="free_growth", screened=False, spread=True)
