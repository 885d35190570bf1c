r"""Droplet-field exchange of the semi-discrete system, as functions of the state.

The 3D model on the grid (7-point Laplacian, droplets through the coupling of
:mod:`~elastocav.validation.coupling`) is

.. math:: \partial_t c = D\nabla_h^2 c - \sum_i q_i\,w_i/h^3,\qquad c_\mathrm{in}\,\dot V_i = q_i,

with the fluxes q_i of :meth:`~elastocav.validation.coupling.DropletCoupling.fluxes` (Eqs. [Phi_eq],
[radial_dynamics]). :func:`compute_exchange` evaluates q for a state; :func:`exchange_field`
turns amounts of material into the field the kernels take them from. Every stepper
(:mod:`~elastocav.validation.steppers`) is built from these two and a diffusion update.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from elastocav.geometry import sphere_radius
from elastocav.parameters import Parameters
from elastocav.validation.coupling import DropletCoupling
from elastocav.validation.dynamics import compute_equilibrium

__all__ = ["Exchange", "compute_exchange", "exchange_field"]


@dataclass(frozen=True, eq=False)
class Exchange:
    """Fluxes of one evaluation and what they were computed from."""

    q: np.ndarray
    """(N,) material flux into each droplet (material/s); 0 for padding."""
    groups: list
    """The coupling's kernel groups for these radii (reuse them to scatter q)."""
    radii: np.ndarray
    """(N,) radii used (padding at the stand-in radius ell)."""
    dc_dV: np.ndarray
    """(N,) dc_eq/dV of each droplet."""
    stiffness: np.ndarray
    """(N,) k_i = -d(dV_i/dt)/dV_i through the droplet's own c_eq, in 1/s: the rate at which a
    droplet relaxes to its equilibrium with the field (theta = 1 divides q by 1 + k dt)."""
    background: np.ndarray
    """(N,) the kernel-averaged background <c_far>_w of each droplet (1/nu): the far field that
    the flux q_i = 4 pi D R_i (c_bg - c_eq) was driven by, before the far-field correction
    (``far_rate``) is added, i.e. c_eq + theta dt q dc_eq/dV / c_in + q / (4 pi D R) + the
    correction m2 far_rate / (6D) taken back out (meaningless for padding). Its rate of change
    estimates the ``far_rate`` of later evaluations (the steppers)."""


def compute_exchange(
    coupling: DropletCoupling,
    params: Parameters,
    thresholds: np.ndarray,
    field: np.ndarray,
    volumes: np.ndarray,
    c_sat: float,
    *,
    dt: float,
    scheme: str,
    theta: float,
    tau: float,
    V_pad: float,
    V_min: float,
    cap: bool = True,
    carried: tuple[np.ndarray, np.ndarray] | None = None,
    far_rate: np.ndarray | None = None,
) -> Exchange:
    """Fluxes q_i for the field and volumes given (see the module docstring).

    Args:
        coupling: kernels of the droplets.
        params: physical parameters.
        thresholds: (N,) pressure-law thresholds.
        field, volumes: the state.
        c_sat: c_sat at the time the equilibrium concentrations are taken.
        dt: the step (the implicit part and the cap on a shrinking droplet use it).
        scheme: the coupling's self-field history rule, ``"euler"`` or ``"exact"``.
        theta: 0 (explicit exchange) or 1 (droplet's own c_eq linearly implicit).
        tau: D dt_history / h^2 for the history sum.
        V_pad: stand-in volume of padding droplets (V = 0).
        V_min: smallest volume an active droplet keeps.
        cap: clip q at -c_in (V - V_min)/dt (a droplet gives away at most what it holds in one
            step). A scheme with a Jacobian (etd2) needs the true rate and limits its stages
            instead: a clipped stiff droplet has a wrong rate, and its W-step goes wrong.
        carried: ``(rho, r)``: the fraction rho_i of droplet i's steady self-field g that the
            field holds from a known recent sink of rate r_i (material/s) instead of from the
            current flux (the steady assumption for that part only). The read then carries
            rho g r/(D h) of own depletion, and the rest (1 - rho) g stays implicit:
            q = 4 pi D R (c_read + rho g r/(D h) - c_eq) / (1 - 4 pi (1 - rho) g R / h). Same q
            as without it when r = q (a steady sink). Used by etd2 (see its stepper).
        far_rate: (N,) an estimate of each droplet's d c_far/dt (1/nu/s), or None: the read is
            then the kernel average of the far field. Given, the read is moved to the far field
            at the droplet's centre, c_read - m2_i far_rate_i / (6 D) (the far-field correction
            of :mod:`~elastocav.validation.coupling`; m2_i = the kernel's second moment).
    """
    pad = volumes <= 0.0
    has_pad = bool(pad.any())
    V = np.where(pad, V_pad, volumes) if has_pad else volumes
    R = sphere_radius(V)
    groups = coupling.groups(R)
    c_read = coupling.read(field, groups)
    c_eq, dc_dV = compute_equilibrium(R, thresholds, c_sat, params)
    g_hist = coupling.self_potential(groups, tau, scheme)
    shift = 0.0
    if far_rate is not None:
        # the point value of the far field: kernel average - (m2/6) lap c_far (coupling docstring)
        shift = coupling.second_moments(groups) * far_rate / (6.0 * params.D)
        c_read = c_read - shift
    if carried is not None:
        rho, r = carried
        c_read = c_read + rho * g_hist * r / (params.D * coupling.box.spacing)
        g_hist = g_hist * (1.0 - rho)
    # self-potential and (sphere) overlap correction: pairs and wall images, a sparse solve
    q = coupling.fluxes(
        groups,
        R,
        c_read,
        c_eq,
        dc_dV,
        tau=tau,
        scheme=scheme,
        D=params.D,
        c_in=params.c_in,
        dt=dt,
        theta=theta,
        active=~pad if has_pad else None,
        g_hist=g_hist,
    )
    # the background that drove q (q / conductance + c_eq, the implicit part included), before
    # the far-field correction: kernel average of the far field, whose rate the steppers track
    background = c_eq + q / (4.0 * math.pi * params.D * R) + shift
    if theta:
        background = background + theta * dt * q * dc_dV / params.c_in
    if cap:
        # a droplet cannot give away more than it holds (keeps V > 0; conservation unaffected)
        q = np.maximum(q, -params.c_in * (V - V_min) / dt)
    if has_pad:
        q[pad] = 0.0
    stiffness = (
        4.0
        * math.pi
        * params.D
        * R
        * dc_dV
        / (params.c_in * (1.0 - 4.0 * math.pi * g_hist * R / coupling.box.spacing))
    )
    return Exchange(
        q=q, groups=groups, radii=R, dc_dV=dc_dV, stiffness=stiffness, background=background
    )


def exchange_field(
    coupling: DropletCoupling, amounts: np.ndarray, groups: list, out: np.ndarray | None = None
) -> np.ndarray:
    """Concentration change (grid shape) that removes ``amounts[i]`` through droplet i's kernel
    (written into ``out`` if given: a float64 grid, overwritten)."""
    out = coupling.scatter(amounts, groups, out)
    out /= coupling.box.cell_volume  # in place: the same bits, no second grid
    return out
