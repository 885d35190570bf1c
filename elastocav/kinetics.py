r"""Local equilibrium at a droplet and its diffusion-limited growth: Eqs. [Phi_eq], [radial_dynamics].

Every model evaluates the concentration right outside a droplet under pressure P here,

.. math:: c_\mathrm{eq}(P, T) = c_\mathrm{sat}(T)\,\exp\!\left(\frac{P}{c_\mathrm{in} k_\mathrm{B} T}\right),

and its inverses. Concentrations in 1/nu, pressures in Pa, lengths in um, times in s.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "equilibrium_concentration",
    "growth_rate",
    "pressure_from_concentration",
    "saturation_for_equilibrium",
]


def equilibrium_concentration(P, c_sat, c_in_kT):
    r"""Concentration right outside a droplet under pressure P, Eq. [Phi_eq]:

    .. math:: c_\mathrm{eq}(P, T) = c_\mathrm{sat}(T)\,\exp\!\left(\frac{P}{c_\mathrm{in} k_\mathrm{B} T}\right)
    """
    return np.asarray(c_sat) * np.exp(np.asarray(P) / c_in_kT)


def pressure_from_concentration(c, c_sat, c_in_kT):
    r"""Inverse of Eq. [Phi_eq] in P: the pressure with c_eq(P) = c,
    :math:`c_\mathrm{in}k_\mathrm{B}T\log(c/c_\mathrm{sat})`.

    For a droplet at threshold P_cav this is its cavitation concentration c_cav = c_eq(P_cav); in
    the dilute phase it is the driving strength g that the local concentration exerts.
    """
    return c_in_kT * np.log(np.asarray(c) / np.asarray(c_sat))


def saturation_for_equilibrium(c: float, P: float, c_in_kT: float) -> float:
    r"""Inverse of Eq. [Phi_eq] in c_sat: the saturation concentration at which c_eq(P) = c,
    :math:`c\,e^{-P/c_\mathrm{in}k_\mathrm{B}T}`.

    With c = c0 this is when a droplet whose growth pressure is P starts to grow in an undepleted
    dilute phase (the cavitation time of the theory).
    """
    return float(c) * math.exp(-float(P) / c_in_kT)


def growth_rate(R, c_local, c_eq, D, c_in):
    r"""Diffusion-limited droplet growth, Eq. [radial_dynamics]:

    .. math:: \frac{dR_i}{dt} = \frac{D}{R_i c_\mathrm{in}}\left[c(\vec x_i) - c_\mathrm{eq}(P(R_i), T)\right]
    """
    return D / (np.asarray(R, dtype=float) * c_in) * (np.asarray(c_local) - np.asarray(c_eq))
