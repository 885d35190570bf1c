"""Mean-field analytic theory of cavitating droplets (main text and SI of the paper)."""

from elastocav.theory.kinetics import (
    equilibrium_concentration,
    growth_rate,
    pressure_from_concentration,
)
from elastocav.theory.pressure import (
    breakage_pressure,
    breakage_pressure_derivative,
    laplace_pressure,
    laplace_pressure_derivative,
    make_pressure,
    neo_hookean_pressure,
    neo_hookean_pressure_derivative,
)

__all__ = [
    "breakage_pressure",
    "breakage_pressure_derivative",
    "equilibrium_concentration",
    "growth_rate",
    "laplace_pressure",
    "laplace_pressure_derivative",
    "make_pressure",
    "neo_hookean_pressure",
    "neo_hookean_pressure_derivative",
    "pressure_from_concentration",
]
