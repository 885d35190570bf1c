r"""Droplet dynamics as pure functions of the state: equilibrium concentrations and fluxes.

Per droplet, Eq. [Phi_eq] with its own pressure law (threshold P_cav^(i) or ell_i):

.. math:: c_\mathrm{eq,i} = c_\mathrm{sat}(t)\,e^{P_i(R_i)/(c_\mathrm{in}k_BT)},\qquad
          \frac{dc_\mathrm{eq,i}}{dV_i} =
          \frac{c_\mathrm{eq,i}\,P_i'(R_i)}{c_\mathrm{in}k_BT\,4\pi R_i^2}.

The material flux into droplet i (Eq. [radial_dynamics] times c_in 4 pi R^2) with the coupling's
self-field correction g_hist (see :mod:`elastocav.validation.coupling`) and, for the stiff part, a
linearly implicit step in the droplet's own c_eq:

.. math:: q_i = \frac{4\pi D R_i\,(c_\mathrm{read} - c_\mathrm{eq,i})}
          {1 - 4\pi g_\mathrm{hist} R_i/h
          + 4\pi D R_i\,\theta\,\Delta t\,c_\mathrm{eq,i}'/c_\mathrm{in}},

theta = 0 for forward Euler, 1 for the implicit exchange of the fast integrator.
"""

from __future__ import annotations

import math

from elastocav.kinetics import equilibrium_concentration
from elastocav.parameters import Parameters

__all__ = ["compute_equilibrium", "compute_fluxes"]


def compute_equilibrium(R, thresholds, c_sat: float, params: Parameters):
    """``(c_eq, dc_eq/dV)`` of each droplet, Eq. [Phi_eq] with the droplet's own pressure law.

    ``thresholds`` are the per-droplet parameters of ``params.material`` (P_cav^(i) or ell_i).
    """
    material = params.material
    c_eq = equilibrium_concentration(material.pressure(R, thresholds), c_sat, params.c_in_kT)
    dc_dV = (
        c_eq * material.pressure_derivative(R, thresholds) / (params.c_in_kT * 4.0 * math.pi * R**2)
    )
    return c_eq, dc_dV


def compute_fluxes(R, c_read, c_eq, dc_dV, g_hist, *, D, c_in, h, dt, theta):
    """Material flux q_i (material/s, > 0 into the droplet); see the module docstring."""
    conductance = 4.0 * math.pi * D * R
    denom = 1.0 - 4.0 * math.pi * g_hist * R / h + theta * conductance * dt * dc_dV / c_in
    return conductance * (c_read - c_eq) / denom
