"""Local equilibrium and droplet growth: Eqs. [Phi_eq] and [radial_dynamics]."""

from __future__ import annotations

import numpy as np

__all__ = ["equilibrium_concentration", "growth_rate", "pressure_from_concentration"]


def equilibrium_concentration(P, c_sat, c_in_kT):
    r"""Concentration right outside a droplet under pressure P, Eq. [Phi_eq]:

    .. math:: c_\mathrm{eq}(P, T) = c_\mathrm{sat}(T)\,\exp\!\left(\frac{P}{c_\mathrm{in} k_\mathrm{B} T}\right)
    """
    return np.asarray(c_sat) * np.exp(np.asarray(P) / c_in_kT)


def pressure_from_concentration(c, c_sat, c_in_kT):
    r"""Inverse of Eq. [Phi_eq]: the pressure P with c_eq(P) = c, :math:`c_\mathrm{in}k_\mathrm{B}T\log(c/c_\mathrm{sat})`.

    For a droplet at threshold P_cav this is its cavitation concentration c_cav = c_eq(P_cav).
    """
    return c_in_kT * np.log(np.asarray(c) / np.asarray(c_sat))


def growth_rate(R, c_local, c_eq, D, c_in):
    r"""Diffusion-limited droplet growth, Eq. [radial_dynamics]:

    .. math:: \frac{dR_i}{dt} = \frac{D}{R_i c_\mathrm{in}}\left[c(\vec x_i) - c_\mathrm{eq}(P(R_i), T)\right]
    """
    return D / (np.asarray(R, dtype=float) * c_in) * (np.asarray(c_local) - np.asarray(c_eq))
