r"""Model ``"cell"`` from the buffered cell's density: Eqs. [C2]-[C3] (no cell run).

The density model ``"cell"`` (:mod:`elastocav.reduced.calibrated`, ``docs/beyond_si_theory.md``,
"The buffered cell") runs the reduced cell model with the sub-cavitation droplets' uptake for
n_cell ([C1]) and takes the rest from the theory:

* **[C2]** :math:`n = n_\mathrm{cell} / G`, G = :data:`CELL_GEOMETRY_FACTOR`, capped at the bound
  min(m, n_thr) of the droplets whose threshold the quench reaches;
* **[C3]** the final radius of the single-sink uptake [A4u] at this n, several generations by
  [A7]'s split scaled to this n ([A5g]), and the polydispersity of Eqs. [A5e]-[A5p]
  (:func:`~elastocav.theory.absorber.prediction_at_densities`, as ``"free_growth"``).

This module is that second part, given n_cell: it needs no cell run and loads neither the cell
model nor numba, so the error map (``elastocav.app.error_map``) builds the model's predictions at
the design points from the stored n_cell of each (``elastocav/data/cell_uptake_predictions.json``)
without them.
"""

from __future__ import annotations

from elastocav.parameters import Parameters
from elastocav.theory.absorber import generation_densities, prediction_at_densities
from elastocav.theory.density import (
    DensityPrediction,
    common_threshold_density,
    density_upper_bound,
    has_common_threshold,
)

__all__ = ["CELL_GEOMETRY_FACTOR", "prediction_from_cell"]

#: G of [C2]: n_cell / n_3D, the buffered cell's density (24 cells, rtol 1e-3, fast path) over the
#: 3D density. Fitted (least squares of log n_cell/n_3D weighted by the 3D standard errors) on the
#: 16 single-rate Breakage FIT points of the reference ensemble in periodic boxes (batch 4, file of
#: 2026-12-22): 0.843 +- 0.014, chi^2/dof 0.55; ``python bench/cell_calibration.py``.
CELL_GEOMETRY_FACTOR = 0.843


def prediction_from_cell(
    params: Parameters, n_cell: float, geometry_factor: float = CELL_GEOMETRY_FACTOR
) -> DensityPrediction:
    """[C2]-[C3] from the buffered cell's density ``n_cell`` (1/um^3; unused for a law with one
    threshold, where n = m)."""
    bound = None
    if has_common_threshold(params):
        densities = [common_threshold_density(params)]
    else:
        # no more than the droplets whose threshold the quench reaches: where the cell is
        # limited by the thresholds rather than by depletion, no packing factor applies
        bound = density_upper_bound(params)
        n = min(n_cell / geometry_factor, bound)
        densities = [n]
        if params.rate_changes:
            # the generations' shares from [A7] (free growth), scaled to this n
            split = generation_densities(params, absorber="free_growth", screened=False)
            densities = [x * n / split[-1] for x in split]
    return prediction_at_densities(
        params, densities, screened=False, spread=True, upper_bound=bound
    )
