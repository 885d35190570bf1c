"""Mean-field analytic theory of cavitating droplets (main text and SI of the paper).

Pressure laws and their closed forms live in :mod:`elastocav.materials`, c_eq in
:mod:`elastocav.kinetics`, sphere and cell geometry in :mod:`elastocav.geometry`. The density theory
follows the material: the SI self-consistency (:mod:`elastocav.theory.density`) for thresholds
spread over droplets (Breakage), every nucleated droplet growing (:mod:`elastocav.theory.neo_hookean`)
for one common growth pressure (Neo-Hookean). Other density models (the grown absorber of
:mod:`elastocav.theory.absorber`, with a fitted or a freely grown absorber, which predict the 3D
solver) are chosen by name with
:func:`predict_density` (:mod:`elastocav.theory.models`). The symbolic derivations live in :mod:`elastocav.theory.symbolic` (imported on demand: sympy is
slow to import) and the SI estimates in :mod:`elastocav.theory.estimates`.
"""

from elastocav.theory.absorber import (
    predict_density_absorber,
    predict_density_free_growth,
    solve_density_absorber,
    solve_density_absorber_many,
)
from elastocav.theory.density import (
    DensityPrediction,
    NoCavitationError,
    check_cavitation_possible,
    cumulative_threshold_distribution,
    density_residual,
    first_cavitation_time,
    growth_law_volume,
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
from elastocav.theory.models import DEFAULT_DENSITY_MODEL, DENSITY_MODELS, predict_density
from elastocav.theory.neo_hookean import (
    common_growth_pressure,
    common_threshold_density,
    has_common_threshold,
    quasi_static_final_radius,
)

__all__ = [
    "DEFAULT_DENSITY_MODEL",
    "DENSITY_MODELS",
    "DensityPrediction",
    "NoCavitationError",
    "StationaryState",
    "cavitation_barrier",
    "check_cavitation_possible",
    "common_growth_pressure",
    "common_threshold_density",
    "cumulative_threshold_distribution",
    "density_residual",
    "elastic_energy",
    "first_cavitation_time",
    "free_energy",
    "growth_law_volume",
    "has_common_threshold",
    "is_stable",
    "predict_density",
    "predict_density_absorber",
    "predict_density_free_growth",
    "quasi_static_final_radius",
    "solve_density",
    "solve_density_absorber",
    "solve_density_absorber_many",
    "solve_density_many",
    "stationary_states",
    "steady_profile",
    "t_bar",
]
