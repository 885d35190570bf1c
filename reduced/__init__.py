"""Reduced model: one cavitating droplet at the centre of a spherical cell of volume 1/n.

:func:`simulate_cell` integrates the radial diffusion of the dilute field around the droplet;
:func:`solve_density_dynamic` finds the density n of cavitated droplets for which the expected
number of further threshold crossings in the cell is exactly one (the dynamic counterpart of the SI
theory).
"""

from .density import DensityDetails, density_dynamic_details, solve_density_dynamic
from .result import CellResult
from .simulate import cell_radius, max_density, simulate_cell
from .state import InnerBoundary

__all__ = [
    "CellResult",
    "DensityDetails",
    "InnerBoundary",
    "cell_radius",
    "density_dynamic_details",
    "max_density",
    "simulate_cell",
    "solve_density_dynamic",
]
