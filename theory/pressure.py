"""Pressure laws P(R) exerted on a droplet of radius R, and their derivatives dP/dR.

All functions are vectorised: ``R`` and every per-droplet parameter broadcast with numpy. Pressures
in Pa, radii in um, surface tension in Pa um.
"""

from __future__ import annotations

import numpy as np

from elastocav.parameters import Parameters, PressureLaw

__all__ = [
    "breakage_pressure",
    "breakage_pressure_derivative",
    "laplace_pressure",
    "laplace_pressure_derivative",
    "make_pressure",
    "neo_hookean_pressure",
    "neo_hookean_pressure_derivative",
]


def laplace_pressure(R, gamma):
    r"""Laplace pressure :math:`P_\gamma = 2\gamma/R` (text after Eq. [Growth_condition])."""
    return 2.0 * np.asarray(gamma) / np.asarray(R, dtype=float)


def laplace_pressure_derivative(R, gamma):
    r""":math:`dP_\gamma/dR = -2\gamma/R^2`."""
    return -2.0 * np.asarray(gamma) / np.asarray(R, dtype=float) ** 2


def neo_hookean_pressure(R, E, ell):
    r"""Neo-Hookean pressure on a spherical cavity, Eq. [NeoHookean_model]:

    .. math:: P^\mathrm{NH}_i(R) = E\left(\frac56 - \frac{2\ell_i}{3R} - \frac{\ell_i^4}{6R^4}\right)

    for :math:`R \ge \ell_i`; it vanishes at :math:`R=\ell_i` and we set it to 0 for
    :math:`R < \ell_i` (a droplet smaller than its cavity does not touch the mesh). It tends to
    5E/6 for :math:`R\to\infty`.
    """
    R = np.asarray(R, dtype=float)
    x = np.asarray(ell) / np.maximum(R, np.finfo(float).tiny)
    p = np.asarray(E) * (5.0 / 6.0 - 2.0 * x / 3.0 - x**4 / 6.0)
    return np.where(x <= 1.0, p, 0.0)


def neo_hookean_pressure_derivative(R, E, ell):
    r""":math:`dP^\mathrm{NH}/dR = E(2\ell/(3R^2) + 2\ell^4/(3R^5))` for R > ell, else 0."""
    R = np.asarray(R, dtype=float)
    ell = np.asarray(ell)
    Rs = np.maximum(R, np.finfo(float).tiny)
    d = np.asarray(E) * (2.0 * ell / (3.0 * Rs**2) + 2.0 * ell**4 / (3.0 * Rs**5))
    return np.where(R > ell, d, 0.0)


def breakage_pressure(R, ell, R_cav, P_cav, P_inf):
    r"""Breakage pressure law, Eq. [Breakage_model]:

    .. math::
        P^\mathrm{BR}_i(R) = \begin{cases} 0 & R<\ell \\
        P_\mathrm{cav}^{(i)} \frac{R-\ell}{R_\mathrm{cav}-\ell} & \ell \le R \le R_\mathrm{cav} \\
        P_\infty & R > R_\mathrm{cav} \end{cases}
    """
    R = np.asarray(R, dtype=float)
    ramp = np.asarray(P_cav) * (R - ell) / (np.asarray(R_cav) - ell)
    return np.where(R < ell, 0.0, np.where(R <= R_cav, ramp, np.asarray(P_inf) + 0.0 * ramp))


def breakage_pressure_derivative(R, ell, R_cav, P_cav, P_inf):
    r""":math:`dP^\mathrm{BR}/dR`: :math:`P_\mathrm{cav}/(R_\mathrm{cav}-\ell)` on the ramp, else 0
    (the drop to :math:`P_\infty` at :math:`R_\mathrm{cav}` is the instability of Eq. [Stability_criterion])."""
    R = np.asarray(R, dtype=float)
    slope = np.asarray(P_cav) / (np.asarray(R_cav) - ell) + 0.0 * R
    inside = (R >= ell) & (R <= R_cav)
    return np.where(inside, slope, 0.0) + 0.0 * np.asarray(P_inf)


def make_pressure(params: Parameters, *, P_cav=None, ell=None):
    """Return ``(pressure, derivative)``: callables R -> P(R) and R -> dP/dR for ``params``.

    The total pressure P = P_gamma + P_E of Eq. [Growth_condition]. Per-droplet parameters: ``P_cav``
    (Breakage; default P_cav_min) or ``ell`` (Neo-Hookean; default params.ell), arrays broadcasting
    with R.
    """
    gamma = params.gamma
    if params.pressure_law is PressureLaw.BREAKAGE:
        p_cav = params.P_cav_min if P_cav is None else P_cav
        args = (params.ell, params.R_cav, p_cav, params.P_inf)

        def pressure(R):
            return breakage_pressure(R, *args) + (laplace_pressure(R, gamma) if gamma else 0.0)

        def derivative(R):
            return breakage_pressure_derivative(R, *args) + (
                laplace_pressure_derivative(R, gamma) if gamma else 0.0
            )
    else:
        mesh = params.ell if ell is None else ell

        def pressure(R):
            return neo_hookean_pressure(R, params.E, mesh) + (
                laplace_pressure(R, gamma) if gamma else 0.0
            )

        def derivative(R):
            return neo_hookean_pressure_derivative(R, params.E, mesh) + (
                laplace_pressure_derivative(R, gamma) if gamma else 0.0
            )

    return pressure, derivative
