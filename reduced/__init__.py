"""Reduced model: one cavitating droplet at the centre of a spherical cell of volume 1/n.

:func:`simulate_cell` integrates the radial diffusion of the dilute field around the droplet;
:func:`solve_density_dynamic` finds the density n of cavitated droplets for which the expected
number of further threshold crossings in the cell is exactly one (the dynamic counterpart of the SI
theory); :func:`solve_generations` splits that density into the generations that cavitate in the
segments of a multi-rate protocol (Fig. 5, SI Fig. [Triple_quench]) and predicts their final radii.

Example (executed by ``tests/reduced/test_example.py``)::

    from elastocav import get_preset
    from elastocav.reduced import density_dynamic_details, simulate_cell

    params = get_preset("fig3_breakage")
    details = density_dynamic_details(params)          # n ~ 3.85e-6 1/um^3, in about a second
    run = simulate_cell(params, details.n, snapshot_times=[details.t_bind])
    print(f"n = {details.n:.3g} 1/um^3 (+-{details.error_estimate:.1%}), R_final = {run.R[-1]:.2f} um")
    run.save("cell.h5")
"""

from .calibrated import CELL_GEOMETRY_FACTOR, CELL_ROOT_XTOL, cell_density, predict_density_cell
from .density import DensityDetails, density_dynamic_details, solve_density_dynamic
from .fast import FastDensity, density_fast
from .generations import GenerationsResult, solve_generations
from .growth import SharingRule, compute_generation_volumes
from .result import CellResult
from .simulate import max_density, simulate_cell
from .state import InnerBoundary

__all__ = [
    "CELL_GEOMETRY_FACTOR",
    "CELL_ROOT_XTOL",
    "CellResult",
    "DensityDetails",
    "FastDensity",
    "GenerationsResult",
    "InnerBoundary",
    "SharingRule",
    "cell_density",
    "compute_generation_volumes",
    "density_dynamic_details",
    "density_fast",
    "max_density",
    "predict_density_cell",
    "simulate_cell",
    "solve_density_dynamic",
    "solve_generations",
]
