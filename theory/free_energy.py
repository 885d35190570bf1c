r"""Free energy of one droplet in an elastic matrix and its stationary states (what Fig. 1 shows).

Energies in Pa um^3 (= 1e-18 J), radii in um, driving strength g in Pa.

.. math:: F(R) = -g\,V + \gamma A + F_E(V), \qquad F_E(V) = \int_0^V P_E\,\mathrm dV'

(Eq. [Free_energy_noP]). Stationary states solve :math:`g = P(R)` (Eq. [Growth_condition]) and are
stable where :math:`P'(R_*) > 0` (Eq. [Stability_criterion]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from elastocav.parameters import Parameters

__all__ = [
    "StationaryState",
    "cavitation_barrier",
    "elastic_energy",
    "free_energy",
    "is_stable",
    "stationary_states",
]


def elastic_energy(R, params: Parameters, *, threshold=None):
    """F_E(R) of the pressure law of ``params`` (``threshold``: the per-droplet parameter of the law,
    P_cav^(i) or ell_i; default the lowest), the closed forms of :mod:`elastocav.materials`."""
    return params.material.elastic_energy(R, threshold)


def free_energy(R, g, params: Parameters, *, threshold=None, include_elastic: bool = True):
    r"""Free energy F(R) = -g V + gamma A + F_E(V), Eq. [Free_energy_noP] (``include_elastic=False``: no mesh, Fig. 1D)."""
    R = np.asarray(R, dtype=float)
    # -g V + gamma A, in this operation order since the first wave (Fig. 1's outputs stay identical)
    F = -g * 4.0 * np.pi / 3.0 * R**3 + params.gamma * 4.0 * np.pi * R**2
    if include_elastic:
        F = F + elastic_energy(R, params, threshold=threshold)
    return F


def is_stable(R, params: Parameters, *, threshold=None):
    """Eq. [Stability_criterion]: a stationary state is stable if P'(R*) > 0."""
    return params.material.pressure_derivative(R, threshold) > 0


@dataclass(frozen=True)
class StationaryState:
    """A radius with g = P(R) (or where g - P changes sign at a jump of P) and its stability."""

    R: float
    stable: bool


def stationary_states(
    g: float, params: Parameters, *, R_max: float, threshold=None, points: int = 4000
) -> list[StationaryState]:
    """All stationary radii in (0, R_max] for driving g: sign changes of g - P(R) on a log grid, refined by brentq.

    Growth happens where g > P (Eq. [Growth_condition]); a state is stable when g - P turns from
    positive to negative with increasing R (P increasing through g, Eq. [Stability_criterion]). At
    the jump of the Breakage law at R_cav the sign change from negative to positive is the unstable
    top of the cavitation barrier.
    """
    # lazy: scipy.optimize costs ~0.1 s of start-up of every command that imports the theory
    from scipy.optimize import brentq

    material = params.material

    def pressure(R):
        return material.pressure(R, threshold)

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


def cavitation_barrier(
    g: float, params: Parameters, *, R_max: float = 100.0, threshold=None
) -> float:
    """Energy (Pa um^3) from the stable mesh-held state to the top of the next barrier (Fig. 1F).

    Returns 0 when no stable state exists below a barrier (g above the cavitation pressure: the
    droplet cavitates freely) and ``inf`` when no barrier follows the stable state (Neo-Hookean
    with g below 5E/6: the droplet stays held forever).
    """
    states = stationary_states(g, params, R_max=R_max, threshold=threshold)
    for k, s in enumerate(states):
        if s.stable:
            tops = [t for t in states[k + 1 :] if not t.stable]
            if not tops:
                return float("inf")
            F = free_energy(np.array([s.R, tops[0].R]), g, params, threshold=threshold)
            return float(F[1] - F[0])
    return 0.0
