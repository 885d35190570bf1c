r"""Geometry of spherical droplets and of the cell of volume 1/n around each cavitated droplet.

One place for the formulas that every model uses: sphere volume and radius, the shell between two
radii, the cell radius :math:`L = (3/(4\pi n))^{1/3}` of the SI theory (section "Theoretical
estimation of cavitated droplet density n") and the mean distance 2L between droplets (the SI's
scale of g(r)). Lengths in um, volumes in um^3, densities in 1/um^3. All functions broadcast.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "FOUR_PI_OVER_3",
    "cell_density",
    "cell_radius",
    "mean_distance",
    "shell_volume",
    "sphere_radius",
    "sphere_volume",
]

#: 4 pi / 3: volume of the unit sphere.
FOUR_PI_OVER_3 = 4.0 * math.pi / 3.0


def sphere_volume(R):
    r""":math:`V = \frac{4\pi}{3}R^3`."""
    return FOUR_PI_OVER_3 * np.asarray(R, dtype=float) ** 3


def sphere_radius(V):
    r""":math:`R = (3V/(4\pi))^{1/3}`, the inverse of :func:`sphere_volume`."""
    return np.cbrt(3.0 * np.asarray(V, dtype=float) / (4.0 * math.pi))


def shell_volume(a, b):
    r"""Volume :math:`\frac{4\pi}{3}(b^3 - a^3)` between radii a and b (negative for b < a).

    Written as (b - a)(a^2 + ab + b^2), so thin shells far from the origin keep their relative
    precision.
    """
    return FOUR_PI_OVER_3 * (b - a) * (a * a + a * b + b * b)


def cell_radius(n):
    r"""Radius of the sphere of volume 1/n around each of n droplets per volume,
    :math:`L = (3/(4\pi n))^{1/3}` (SI, the cell of the density theory)."""
    return np.cbrt(3.0 / (4.0 * math.pi * np.asarray(n, dtype=float)))


def cell_density(L):
    r"""Density n whose cell has radius L, :math:`n = 3/(4\pi L^3)` (inverse of :func:`cell_radius`)."""
    return 3.0 / (4.0 * math.pi * np.asarray(L, dtype=float) ** 3)


def mean_distance(density: float) -> float:
    r"""The SI's mean distance between droplets, :math:`2L = 2(3/(4\pi n))^{1/3}` (NaN for n <= 0)."""
    if not density > 0:
        return math.nan
    return float(2.0 * cell_radius(density))
