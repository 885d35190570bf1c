"""Geometric radial grid of the spherical cell: faces, cell volumes, centres, face areas.

The cell is the shell ``r_in <= r <= L`` around the central droplet. Faces are geometric,

.. math:: r_f = r_\\mathrm{in}^{1 - f/N} L^{f/N}, \\qquad f = 0, \\dots, N,

so every cell has the same ratio of outer to inner radius. This resolves the :math:`1/r` part of the
depleted profile (Eq. [phi_of_r]) near the droplet with few cells, and keeps resolving it when the
inner radius moves with the droplet (the whole grid is a function of ``r_in`` only).
"""

from __future__ import annotations

import numpy as np

from elastocav.geometry import shell_volume

__all__ = ["compute_centres", "compute_faces", "compute_shell_volumes"]


def compute_faces(r_in: float, L: float, n_cells: int) -> np.ndarray:
    """Face radii ``(n_cells + 1,)`` of the geometric grid from ``r_in`` to ``L`` (both in um)."""
    s = np.arange(n_cells + 1) / n_cells
    faces = r_in ** (1.0 - s) * L**s
    faces[0], faces[-1] = r_in, L  # exact end points, whatever pow rounds to
    return faces


def compute_shell_volumes(faces: np.ndarray) -> np.ndarray:
    """Volumes ``(N,)`` of the shells between consecutive faces, 4 pi/3 (b^3 - a^3), in um^3.

    Written as (b - a)(a^2 + ab + b^2) so thin shells far from the origin keep their relative
    precision.
    """
    return shell_volume(faces[:-1], faces[1:])


def compute_centres(faces: np.ndarray) -> np.ndarray:
    """Cell centres ``(N,)``: midpoints of the faces (um), where c is second-order accurate."""
    return 0.5 * (faces[:-1] + faces[1:])
