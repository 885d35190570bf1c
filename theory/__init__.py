"""Mean-field analytic theory of cavitating droplets (main text and SI of the paper).

The symbolic derivations live in :mod:`elastocav.theory.symbolic` (imported on demand: sympy is
slow to import) and the SI estimates in :mod:`elastocav.theory.estimates`.
"""

from elastocav.theory.density import (
    DensityPrediction,
    NoCavitationError,
    cell_radius,
    check_cavitation_possible,
    cumulative_threshold_distribution,
    density_residual,
    first_cavitation_time,
    growth_law_volume,
    predict_density,
    solve_density,
    solve_density_many,
    steady_profile,
    t_bar,
)
from elastocav.theory.free_energy import (
    StationaryState,
    cavitation_barrier,
    elastic_energy,
    free_energy,
    is_stable,
    stationary_states,
)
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
    "DensityPrediction",
    "NoCavitationError",
    "StationaryState",
    "breakage_pressure",
    "breakage_pressure_derivative",
    "cavitation_barrier",
    "cell_radius",
    "check_cavitation_possible",
    "cumulative_threshold_distribution",
    "density_residual",
    "elastic_energy",
    "equilibrium_concentration",
    "first_cavitation_time",
    "free_energy",
    "growth_law_volume",
    "growth_rate",
    "is_stable",
    "laplace_pressure",
    "laplace_pressure_derivative",
    "make_pressure",
    "neo_hookean_pressure",
    "neo_hookean_pressure_derivative",
    "predict_density",
    "pressure_from_concentration",
    "solve_density",
    "solve_density_many",
    "stationary_states",
    "steady_profile",
    "t_bar",
]
