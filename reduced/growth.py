"""Growth of several generations of cavitated droplets that share the excess material.

The paper's growth law (Eq. [Droplet_long_term_growth]) assumes that the cavitated droplets, of
density n, absorb all excess material, :math:`n\\,c_\\mathrm{in}\\,dV/dt = \\alpha`. With
generations k = 1, 2, ... of densities n_k that cavitate at times t_k (each starting at V_cav),
the same assumption for a protocol with rate :math:`\\alpha(t) = -dc_\\mathrm{sat}/dt` reads

.. math::
    \\sum_{k:\\,t_k \\le t} n_k\\,c_\\mathrm{in}\\,\\frac{dV_k}{dt} = \\alpha(t),
    \\qquad V_k(t_k) = V_\\mathrm{cav},

and its integral is the material balance

.. math::
    \\sum_{k:\\,t_k \\le t} n_k\\,c_\\mathrm{in}\\bigl(V_k(t) - V_\\mathrm{cav}\\bigr)
    = c_\\mathrm{sat}(t_1) - c_\\mathrm{sat}(t).

As in the paper's equation, the material that brings each droplet to V_cav, the supersaturation
left at t_1 and the offset c_eq(P_inf) - c_sat of the dilute phase are not counted. One equation
cannot say how the generations share the material; :class:`SharingRule` picks a rule:

* ``DIFFUSION_LIMITED`` (default): every cavitated droplet sits at c_eq(P_inf) (Eq.
  [Breakage_model], R > R_cav) in the same mean far field c, so Eq. [radial_dynamics],
  :math:`dR_k/dt = D (c - c_\\mathrm{eq}(P_\\infty))/(R_k c_\\mathrm{in})`, gives every droplet the
  same :math:`d(R_k^2)/dt`: :math:`R_k^2(t) = R_\\mathrm{cav}^2 + s(t) - s(t_k)`. The uptake is
  quasi-static and proportional to R (larger droplets take more volume per time).
* ``EQUAL_VOLUME_RATE``: every droplet gains the same volume per time, the assumption behind the
  paper's single-generation law: :math:`V_k(t) = V_\\mathrm{cav} + s(t) - s(t_k)`.

In both cases one shared coordinate s(t) (s(t_1) = 0) is fixed by the balance, solved at each
cavitation time and at the end: in closed form for equal volume rates, by a bracketed root of a
monotone function to round-off for the diffusion-limited rule. The balance therefore holds to
round-off in both.
"""

from __future__ import annotations

import enum
import math

import numpy as np
from scipy.optimize import brentq

from elastocav.geometry import FOUR_PI_OVER_3

__all__ = ["SharingRule", "compute_generation_volumes"]


class SharingRule(enum.Enum):
    """How generations of cavitated droplets share the excess material (see the module docstring)."""

    DIFFUSION_LIMITED = "diffusion"
    """Uptake proportional to R: equal d(R^2)/dt for all droplets (Eq. [radial_dynamics])."""
    EQUAL_VOLUME_RATE = "volume"
    """Equal dV/dt for all droplets (the paper's growth-law argument)."""


def _volumes(s: float, s_start: np.ndarray, R_cav: float, rule: SharingRule) -> np.ndarray:
    """Volumes (um^3) of generations that started at shared coordinates ``s_start``, now at ``s``."""
    grown = np.maximum(s - s_start, 0.0)
    if rule is SharingRule.EQUAL_VOLUME_RATE:
        return FOUR_PI_OVER_3 * R_cav**3 + grown
    return FOUR_PI_OVER_3 * (R_cav**2 + grown) ** 1.5


def _solve_shared(
    target: float,
    densities: np.ndarray,
    s_start: np.ndarray,
    c_in: float,
    R_cav: float,
    rule: SharingRule,
) -> float:
    """The shared coordinate s at which the present generations hold ``target`` (1/nu)."""
    V_cav = FOUR_PI_OVER_3 * R_cav**3

    def excess(s: float) -> float:
        return float(np.sum(densities * c_in * (_volumes(s, s_start, R_cav, rule) - V_cav)))

    s_lo = float(np.max(s_start))  # all present droplets grow from here on
    held = excess(s_lo)
    if target <= held:
        return s_lo
    if rule is SharingRule.EQUAL_VOLUME_RATE:  # linear in s above s_lo
        return s_lo + (target - held) / (c_in * float(np.sum(densities)))
    # excess grows at least like n_total c_in 4 pi R_cav^2 / 2 per unit s (dV/ds = 2 pi R): bracket
    slope = c_in * float(np.sum(densities)) * 2.0 * math.pi * R_cav
    s_hi = s_lo + (target - held) / slope
    return brentq(lambda s: excess(s) - target, s_lo, s_hi, xtol=1e-15 * s_hi, rtol=1e-15)


def compute_generation_volumes(
    densities,
    onset_times,
    c_sat,
    t_end: float,
    *,
    c_in: float,
    R_cav: float,
    rule: SharingRule = SharingRule.DIFFUSION_LIMITED,
) -> tuple[np.ndarray, float]:
    """Volumes of every generation at ``t_end`` from the material balance (module docstring).

    Args:
        densities: n_k in 1/um^3 ``(G,)``, all > 0.
        onset_times: cavitation times t_k in s ``(G,)``, non-decreasing.
        c_sat: callable t -> c_sat(t) in 1/nu (:meth:`CoolingProtocol.c_sat`).
        t_end: time of the volumes (s), >= t_1.
        c_in, R_cav: droplet concentration (1/nu) and cavitation radius (um).
        rule: the :class:`SharingRule`.

    Returns:
        ``(volumes, balance_error)``: V_k(t_end) in um^3 ``(G,)`` and the relative residual of the
        balance, ``|sum n_k c_in (V_k - V_cav) - (c_sat(t_1) - c_sat(t_end))|`` / (c_sat(t_1) -
        c_sat(t_end)) (0 when the right side is 0). Generations with t_k > t_end keep V_cav. Empty
        input gives empty volumes and a NaN balance error.
    """
    n = np.asarray(densities, dtype=float).ravel()
    t = np.asarray(onset_times, dtype=float).ravel()
    if n.shape != t.shape:
        raise ValueError(
            f"parameters densities and onset_times: shapes {n.shape} and {t.shape} differ"
        )
    if n.size == 0:
        return np.empty(0), math.nan
    if np.any(~np.isfinite(n)) or np.any(n <= 0.0):
        raise ValueError(f"parameter densities={densities!r}: must be finite and > 0")
    if np.any(~np.isfinite(t)) or np.any(np.diff(t) < 0.0):
        raise ValueError(f"parameter onset_times={onset_times!r}: must be finite, non-decreasing")
    if not isinstance(rule, SharingRule):
        raise ValueError(f"parameter rule={rule!r}: must be a SharingRule member")
    c1 = float(c_sat(t[0]))
    s_start = np.zeros(n.size)
    for k in range(1, n.size):
        if t[k] > t_end:
            s_start[k:] = math.inf
            break
        s_start[k] = _solve_shared(c1 - float(c_sat(t[k])), n[:k], s_start[:k], c_in, R_cav, rule)
    present = np.isfinite(s_start)
    target = c1 - float(c_sat(t_end))
    s_end = _solve_shared(target, n[present], s_start[present], c_in, R_cav, rule)
    volumes = np.full(n.size, FOUR_PI_OVER_3 * R_cav**3)
    volumes[present] = _volumes(s_end, s_start[present], R_cav, rule)
    held = float(np.sum(n * c_in * (volumes - FOUR_PI_OVER_3 * R_cav**3)))
    balance_error = abs(held - target) / target if target > 0.0 else 0.0
    return volumes, balance_error
