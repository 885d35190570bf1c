r"""Free energy of one droplet in an elastic matrix and its stationary states (what Fig. 1 shows).

Energies in Pa um^3 (= 1e-18 J), radii in um, driving strength g in Pa.

.. math:: F(R) = -g\,V + \gamma A + F_E(V), \qquad F_E(V) = \int_0^V P_E\,\mathrm dV'

(Eq. [Free_energy_noP]). Stationary states solve :math:`g = P(R)` (Eq. [Growth_condition]) and are
stable where :math:`P'(R_*) > 0` (Eq. [Stability_criterion]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from elastocav.parameters import Parameters, PressureLaw
from elastocav.theory.pressure import make_pressure

__all__ = [
    "StationaryState",
    "breakage_elastic_energy",
    "cavitation_barrier",
    "elastic_energy",
    "free_energy",
    "is_stable",
    "neo_hookean_elastic_energy",
    "stationary_states",
]


def neo_hookean_elastic_energy(R, E, ell):
    r""":math:`F_E = \int_\ell^R P^\mathrm{NH}\,4\pi R'^2 dR'
    = \frac{2\pi E}{9R}\left[R(5R^3 - 6R^2\ell - 2\ell^3) + 3\ell^4\right]` for R >= ell, else 0
    (derived in :func:`elastocav.theory.symbolic.derive_elastic_energy`)."""
    R = np.maximum(np.asarray(R, dtype=float), ell)
    return (
        2.0
        * np.pi
        * E
        * (R * (5.0 * R**3 - 6.0 * R**2 * ell - 2.0 * ell**3) + 3.0 * ell**4)
        / (9.0 * R)
    )


def breakage_elastic_energy(R, ell, R_cav, P_cav, P_inf):
    r""":math:`F_E = \int_\ell^R P^\mathrm{BR}\,4\pi R'^2 dR'`: on the ramp
    :math:`\frac{\pi P_\mathrm{cav}}{3(R_\mathrm{cav}-\ell)}(3R^4 - 4R^3\ell + \ell^4)`, beyond R_cav that at
    R_cav plus :math:`\frac{4\pi}{3}P_\infty(R^3 - R_\mathrm{cav}^3)`."""
    R = np.asarray(R, dtype=float)
    x = np.clip(R, ell, R_cav)
    ramp = np.pi * P_cav * (3.0 * x**4 - 4.0 * x**3 * ell + ell**4) / (3.0 * (R_cav - ell))
    return ramp + 4.0 * np.pi / 3.0 * P_inf * (np.maximum(R, R_cav) ** 3 - R_cav**3)


def elastic_energy(R, params: Parameters, *, P_cav=None, ell=None):
    """F_E(R) of the pressure law of ``params`` (per-droplet P_cav or ell as in :func:`make_pressure`)."""
    if params.pressure_law is PressureLaw.BREAKAGE:
        p_cav = params.P_cav_min if P_cav is None else P_cav
        return breakage_elastic_energy(R, params.ell, params.R_cav, p_cav, params.P_inf)
    return neo_hookean_elastic_energy(R, params.E, params.ell if ell is None else ell)


def free_energy(R, g, params: Parameters, *, P_cav=None, ell=None, include_elastic: bool = True):
    r"""Free energy F(R) = -g V + gamma A + F_E(V), Eq. [Free_energy_noP] (``include_elastic=False``: no mesh, Fig. 1D)."""
    R = np.asarray(R, dtype=float)
    F = -g * 4.0 * np.pi / 3.0 * R**3 + params.gamma * 4.0 * np.pi * R**2
    if include_elastic:
        F = F + elastic_energy(R, params, P_cav=P_cav, ell=ell)
    return F


def is_stable(R, params: Parameters, *, P_cav=None, ell=None):
    """Eq. [Stability_criterion]: a stationary state is stable if P'(R*) > 0."""
    _, derivative = make_pressure(params, P_cav=P_cav, ell=ell)
    return derivative(R) > 0


@dataclass(frozen=True)
class StationaryState:
    """A radius with g = P(R) (or where g - P changes sign at a jump of P) and its stability."""

    R: float
    stable: bool


def stationary_states(
    g: float, params: Parameters, *, R_max: float, P_cav=None, ell=None, points: int = 4000
) -> list[StationaryState]:
    """All stationary radii in (0, R_max] for driving g: sign changes of g - P(R) on a log grid, refined by brentq.

    Growth happens where g > P (Eq. [Growth_condition]); a state is stable when g - P turns from
    positive to negative with increasing R (P increasing through g, Eq. [Stability_criterion]). At
    the jump of the Breakage law at R_cav the sign change from negative to positive is the unstable
    top of the cavitation barrier.
    """
    pressure, _ = make_pressure(params, P_cav=P_cav, ell=ell)
    R = np.geomspace(min(params.ell, params.R_cav) * 1e-3, R_max, points)
    # insert the kinks of the pressure laws so that jumps are located exactly
    R = np.unique(
        np.concatenate([R, [params.ell, params.R_cav, np.nextafter(params.R_cav, np.inf)]])
    )
    R = R[R <= R_max]
    f = g - pressure(R)
    states = []
    for i in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
        a, b = R[i], R[i + 1]
        root = (
            a
            if np.nextafter(a, np.inf) >= b
            else brentq(lambda x: g - float(pressure(x)), a, b, xtol=1e-14)
        )
        states.append(StationaryState(R=float(root), stable=bool(f[i] > 0)))
    return states


def cavitation_barrier(g: float, params: Parameters, *, R_max: float = 100.0, P_cav=None) -> float:
    """Energy (Pa um^3) from the stable mesh-held state to the top of the next barrier (Fig. 1F).

    Returns 0 when no stable state exists below a barrier (g above the cavitation pressure: the
    droplet cavitates freely) and ``inf`` when no barrier follows the stable state (Neo-Hookean
    with g below 5E/6: the droplet stays held forever).
    """
    states = stationary_states(g, params, R_max=R_max, P_cav=P_cav)
    for k, s in enumerate(states):
        if s.stable:
            tops = [t for t in states[k + 1 :] if not t.stable]
            if not tops:
                return float("inf")
            F = free_energy(np.array([s.R, tops[0].R]), g, params, P_cav=P_cav)
            return float(F[1] - F[0])
    return 0.0
