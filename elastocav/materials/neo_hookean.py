r"""The Neo-Hookean law, Eq. [NeoHookean_model]: a spherical cavity in an incompressible rubber.

.. math:: P^\mathrm{NH}_i(R) = E\left(\frac56 - \frac{2\ell_i}{3R} - \frac{\ell_i^4}{6R^4}\right)
          \quad (R \ge \ell_i), \qquad 0 \quad (R < \ell_i).

It increases monotonically to 5E/6: a droplet is held at the radius where P = g as long as the
driving strength g stays below 5E/6 and grows without bound above it, whatever its mesh size ell_i
(uniform in [ell, ell_max], Fig. 2 caption). So the growth threshold is the same for every droplet.
"""

from __future__ import annotations

import numpy as np

from .base import Material, UniformThresholds

__all__ = [
    "NeoHookean",
    "neo_hookean_elastic_energy",
    "neo_hookean_pressure",
    "neo_hookean_pressure_derivative",
]

#: P^NH tends to this multiple of E for R -> infinity.
LIMIT_OVER_E = 5.0 / 6.0


def neo_hookean_pressure(R, E, ell):
    """Neo-Hookean pressure, Eq. [NeoHookean_model], 0 below ell (a droplet smaller than its
    cavity does not touch the mesh); broadcasts."""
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


class NeoHookean(Material):
    """Neo-Hookean law; the per-droplet parameter is the mesh size ell_i in um."""

    name = "neo-hookean"
    title = "Neo-Hookean"
    supports = frozenset({"theory", "reduced", "3d"})
    threshold_name = "ell"
    threshold_unit = "um"
    lowest_growth_threshold = "5E/6"

    @classmethod
    def parameter_constraints(cls, params):
        return [
            (
                "R_cav",
                params.R_cav > params.ell_max,
                f"> ell_max = {params.ell_max} (largest mesh size)",
            )
        ]

    def thresholds(self) -> UniformThresholds:
        """ell_i uniform in [ell, ell_max] (Fig. 2 caption)."""
        return UniformThresholds.between(self.params.ell, self.params.ell_max)

    def elastic_pressure(self, R, threshold=None):
        return neo_hookean_pressure(R, self.params.E, self._threshold(threshold))

    def elastic_pressure_derivative(self, R, threshold=None):
        return neo_hookean_pressure_derivative(R, self.params.E, self._threshold(threshold))

    def elastic_energy(self, R, threshold=None):
        return neo_hookean_elastic_energy(R, self.params.E, self._threshold(threshold))

    def intact_pressure(self, R, threshold=None):
        """Eq. [NeoHookean_model] itself: nothing breaks."""
        return self.elastic_pressure(R, threshold)

    def broken_pressure(self, R, threshold=None):
        """Eq. [NeoHookean_model] itself: nothing breaks."""
        return self.elastic_pressure(R, threshold)

    def threshold_error(self, threshold: float) -> str | None:
        if np.isfinite(threshold) and 0.0 < threshold < self.params.R_cav:
            return None
        return f"(0, R_cav={self.params.R_cav}) um (a mesh size ell_i)"

    def growth_pressure(self, threshold=None):
        """5E/6 for every ell_i: the supremum of Eq. [NeoHookean_model]."""
        limit = LIMIT_OVER_E * self.params.E
        return np.full(np.shape(self._threshold(threshold)), limit)

    def growth_thresholds(self) -> UniformThresholds:
        limit = LIMIT_OVER_E * self.params.E
        return UniformThresholds.between(limit, limit)

    def cavitated_pressure(self) -> float:
        return LIMIT_OVER_E * self.params.E
