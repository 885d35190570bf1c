r"""The Breakage law, Eq. [Breakage_model]: the mesh resists linearly up to R_cav, then breaks.

.. math::
    P^\mathrm{BR}_i(R) = \begin{cases} 0 & R<\ell \\
    P_\mathrm{cav}^{(i)} \frac{R-\ell}{R_\mathrm{cav}-\ell} & \ell \le R \le R_\mathrm{cav} \\
    P_\infty & R > R_\mathrm{cav} \end{cases}

Per droplet the threshold P_cav^(i) is uniform in [P_cav^min, P_cav^min + eta] (the distribution
whose CDF is Eq. [Cummulative_distribution] over its whole range); a droplet grows without bound
once the driving strength exceeds its threshold, and then feels P_inf.
"""

from __future__ import annotations

import numpy as np

from elastocav.geometry import FOUR_PI_OVER_3

from .base import Material, UniformThresholds

__all__ = [
    "Breakage",
    "breakage_elastic_energy",
    "breakage_pressure",
    "breakage_pressure_derivative",
    "breakage_ramp",
]


def breakage_ramp(R, ell, R_cav, P_cav):
    r"""The intact-mesh branch of Eq. [Breakage_model], :math:`P_\mathrm{cav}(R-\ell)/(R_\mathrm{cav}-\ell)`,
    for any R (not clipped: callers continue it beyond R_cav or clamp R at ell where they need to)."""
    return np.asarray(P_cav) * (R - ell) / (np.asarray(R_cav) - ell)


def breakage_pressure(R, ell, R_cav, P_cav, P_inf):
    """Breakage pressure law, Eq. [Breakage_model] (see the module docstring); broadcasts."""
    R = np.asarray(R, dtype=float)
    ramp = breakage_ramp(R, ell, R_cav, P_cav)
    return np.where(R < ell, 0.0, np.where(R <= R_cav, ramp, np.asarray(P_inf) + 0.0 * ramp))


def breakage_pressure_derivative(R, ell, R_cav, P_cav, P_inf):
    r""":math:`dP^\mathrm{BR}/dR`: :math:`P_\mathrm{cav}/(R_\mathrm{cav}-\ell)` on the ramp, else 0
    (the drop to :math:`P_\infty` at :math:`R_\mathrm{cav}` is the instability of Eq. [Stability_criterion])."""
    R = np.asarray(R, dtype=float)
    slope = np.asarray(P_cav) / (np.asarray(R_cav) - ell) + 0.0 * R
    inside = (R >= ell) & (R <= R_cav)
    return np.where(inside, slope, 0.0) + 0.0 * np.asarray(P_inf)


def breakage_elastic_energy(R, ell, R_cav, P_cav, P_inf):
    r""":math:`F_E = \int_\ell^R P^\mathrm{BR}\,4\pi R'^2 dR'`: on the ramp
    :math:`\frac{\pi P_\mathrm{cav}}{3(R_\mathrm{cav}-\ell)}(3R^4 - 4R^3\ell + \ell^4)`, beyond R_cav that at
    R_cav plus :math:`\frac{4\pi}{3}P_\infty(R^3 - R_\mathrm{cav}^3)` (derived in
    :func:`elastocav.theory.symbolic.derive_elastic_energy`)."""
    R = np.asarray(R, dtype=float)
    x = np.clip(R, ell, R_cav)
    ramp = np.pi * P_cav * (3.0 * x**4 - 4.0 * x**3 * ell + ell**4) / (3.0 * (R_cav - ell))
    return ramp + FOUR_PI_OVER_3 * P_inf * (np.maximum(R, R_cav) ** 3 - R_cav**3)


class Breakage(Material):
    """Breakage law; the per-droplet parameter is the cavitation pressure P_cav^(i) in Pa."""

    name = "breakage"
    title = "Breakage"
    supports = frozenset({"theory", "reduced", "3d"})
    threshold_name = "P_cav"
    threshold_unit = "Pa"
    lowest_growth_threshold = "P_cav_min"
    cell_uptake = True

    @classmethod
    def parameter_constraints(cls, params):
        return [
            (
                "P_inf",
                params.P_inf < params.P_cav_min,
                f"< P_cav_min = {params.P_cav_min} (a broken mesh resists less)",
            )
        ]

    def thresholds(self) -> UniformThresholds:
        """P_cav^(i) uniform in [P_cav_min, P_cav_min + eta] (Eq. [Cummulative_distribution])."""
        return UniformThresholds.starting_at(self.params.P_cav_min, self.params.eta)

    def _args(self, threshold):
        p = self.params
        return p.ell, p.R_cav, self._threshold(threshold), p.P_inf

    def elastic_pressure(self, R, threshold=None):
        return breakage_pressure(R, *self._args(threshold))

    def pressure_jump_radius(self) -> float:
        """R_cav: the pressure drops from P_cav^(i) to P_inf there."""
        return float(self.params.R_cav)

    def elastic_pressure_derivative(self, R, threshold=None):
        return breakage_pressure_derivative(R, *self._args(threshold))

    def elastic_energy(self, R, threshold=None):
        return breakage_elastic_energy(R, *self._args(threshold))

    def intact_pressure(self, R, threshold=None):
        """The ramp, 0 below ell and continued beyond R_cav (the cell model's pre-cavitation law)."""
        p = self.params
        return breakage_ramp(np.maximum(R, p.ell), p.ell, p.R_cav, self._threshold(threshold))

    def broken_pressure(self, R, threshold=None):
        """P_inf: the broken mesh, whatever the radius."""
        return self.params.P_inf

    def threshold_error(self, threshold: float) -> str | None:
        if np.isfinite(threshold) and threshold > self.params.P_inf:
            return None
        return f"(P_inf={self.params.P_inf}, inf)"

    def growth_pressure(self, threshold=None):
        """The droplet's own threshold: the ramp's top at R_cav, above P_inf beyond it."""
        return np.asarray(self._threshold(threshold), dtype=float)

    def growth_thresholds(self) -> UniformThresholds:
        return self.thresholds()

    def cavitated_pressure(self) -> float:
        return self.params.P_inf

    def self_consistency_inputs(self) -> dict[str, float]:
        """The SI theory is written in this law's own parameters: P_cav_min, eta/m, P_inf."""
        p = self.params
        return {"P_cav_min": p.P_cav_min, "eta_over_m": p.eta_over_m, "P_inf": p.P_inf}
