"""Order-of-magnitude estimates of the SI: nucleation and Ostwald ripening.

Inputs in the package units (um, s, Pa, Pa um for surface tension); energies returned in J where
the SI quotes J. Defaults are the SI's values.
"""

from __future__ import annotations

import math

from elastocav.parameters import GAMMA_MEASURED

__all__ = [
    "BOLTZMANN",
    "capillary_length",
    "nucleation_barrier",
    "nucleation_driving_strength",
    "nucleation_radius",
    "nucleation_suppression",
    "ostwald_rate",
    "ostwald_time",
    "thermal_energy",
]

#: Boltzmann constant in J/K (exact, SI 2019).
BOLTZMANN = 1.380649e-23
#: 1 Pa um^3 in J.
PA_UM3_IN_J = 1e-18


def thermal_energy(T: float = 300.0) -> float:
    """k_B T in J (the SI quotes barriers in units of k_B T at room temperature, T ~ 300 K)."""
    return BOLTZMANN * T


def nucleation_driving_strength(c0: float, delta_c: float, c_in_kT: float) -> float:
    r"""Largest driving strength for nucleation, SI: :math:`g \approx c_\mathrm{in}k_BT\log(c_0/(c_0-\Delta c))`, in Pa."""
    if not 0 < delta_c < c0:
        raise ValueError(f"parameter delta_c={delta_c!r} outside the allowed range (0, c0={c0})")
    return c_in_kT * math.log(c0 / (c0 - delta_c))


def nucleation_radius(g: float, gamma: float = GAMMA_MEASURED) -> float:
    r"""Critical nucleus :math:`R_\mathrm{nuc} = 2\gamma/g` in um (SI: 3.09 nm)."""
    return 2.0 * gamma / g


def nucleation_barrier(g: float, gamma: float = GAMMA_MEASURED) -> float:
    r"""Nucleation barrier :math:`\Delta\mathcal F_\mathrm{nuc} = 16\pi\gamma^3/(3g^2)` in J (SI: 1.76e-19 J)."""
    return 16.0 * math.pi * gamma**3 / (3.0 * g**2) * PA_UM3_IN_J


def nucleation_suppression(g: float, gamma: float = GAMMA_MEASURED, T: float = 300.0) -> float:
    r"""Boltzmann factor :math:`e^{-\Delta\mathcal F_\mathrm{nuc}/k_BT}` of classical nucleation (SI: ~1e-19)."""
    return math.exp(-nucleation_barrier(g, gamma) / thermal_energy(T))


def capillary_length(gamma: float = GAMMA_MEASURED, c_in_kT: float = 11e6) -> float:
    r"""Capillary length :math:`\ell_\gamma = 2\gamma/(c_\mathrm{in}k_BT)` in um (SI: 0.8 nm)."""
    return 2.0 * gamma / c_in_kT


def ostwald_rate(
    R: float = 10.0,
    D: float = 50.0,
    c_eq_over_c_in: float = 0.054,
    gamma: float = GAMMA_MEASURED,
    c_in_kT: float = 11e6,
) -> float:
    r"""Fastest Ostwald-ripening mode :math:`\lambda = \frac{D\ell_\gamma}{R^3}\frac{c_\mathrm{eq}}{c_\mathrm{in}}` in 1/s.

    With the SI's inputs (R = 10 um, D = 50 um^2/s, c_eq/c_in = 0.054) this gives 2.16e-6 1/s; the SI
    prints 2.14e-6 1/s (see docs/paper_discrepancies.md).
    """
    return D * capillary_length(gamma, c_in_kT) / R**3 * c_eq_over_c_in


def ostwald_time(
    R: float = 10.0,
    D: float = 50.0,
    c_eq_over_c_in: float = 0.054,
    gamma: float = GAMMA_MEASURED,
    c_in_kT: float = 11e6,
) -> float:
    r"""Ostwald time scale :math:`\tau = 1/\lambda` in s (SI: about 130 h)."""
    return 1.0 / ostwald_rate(R, D, c_eq_over_c_in, gamma, c_in_kT)
