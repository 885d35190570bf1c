"""Full 3D many-droplet solver: immobile droplets growing in a diffusing dilute field.

Build droplets with :func:`sample_droplets`, a :class:`Box`, and call :func:`simulate_droplets`;
analyse the result with :mod:`elastocav.validation.analysis`.
"""

from elastocav.validation.config import Integrator, SolverConfig
from elastocav.validation.coupling import Coupling
from elastocav.validation.droplets import Droplets, sample_droplets
from elastocav.validation.grid import Box
from elastocav.validation.nucleation import NucleationEvents, sample_nucleation
from elastocav.validation.results import SimulationResult
from elastocav.validation.simulate import compute_material, simulate_droplets

__all__ = [
    "Box",
    "Coupling",
    "Droplets",
    "Integrator",
    "NucleationEvents",
    "SimulationResult",
    "SolverConfig",
    "compute_material",
    "sample_droplets",
    "sample_nucleation",
    "simulate_droplets",
]
