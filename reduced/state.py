"""State of the cell model: the dilute field on its grid and the central droplet."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from .grid import compute_faces

__all__ = ["CellGeometry", "CellState", "InnerBoundary"]


class InnerBoundary(enum.Enum):
    """Where the field's inner (absorbing) boundary sits."""

    MOVING = "moving"
    """At the droplet surface r = R(t); the grid moves with the droplet (default)."""
    FIXED_AT_R_CAV = "fixed"
    """At r = R_cav for all times, as in the SI steady theory; the droplet volume is bookkept."""


@dataclass(frozen=True)
class CellGeometry:
    """The spherical cell: outer radius ``L`` (um), number of radial cells, inner-boundary mode."""

    L: float
    n_cells: int
    inner: InnerBoundary
    R_cav: float

    def faces(self, R: float) -> np.ndarray:
        """Face radii (um) when the droplet has radius ``R``."""
        r_in = R if self.inner is InnerBoundary.MOVING else self.R_cav
        return compute_faces(r_in, self.L, self.n_cells)


@dataclass(frozen=True)
class CellState:
    """Everything that evolves: time, field, droplet.

    Attributes:
        t: time (s).
        c: dilute concentrations ``(n_cells,)`` in 1/nu, on the grid ``geometry.faces(R)``.
        R: radius of the central droplet (um).
        droplet_material: material in the droplet (1/nu um^3); c_in * 4 pi R^3/3 up to the step
        solver's
            tolerance, and exactly what the field gave it (so that the balance closes to round-off).
        cavitated: whether the central droplet has broken the mesh.
        t_cav: time of cavitation (s), NaN before.
    """

    t: float
    c: np.ndarray
    R: float
    droplet_material: float
    cavitated: bool = False
    t_cav: float = math.nan
