r"""Density model ``"cell"``: the cell model with the sub-cavitation droplets' uptake, scaled by
one geometric constant (issue 11; ``docs/beyond_si_theory.md``, "The buffered cell").

The model, in three parts:

* **[C1] The buffered cell.** The reduced cell model (:mod:`elastocav.reduced`: one cavitated
  droplet at the centre of a spherical cell of volume 1/n, the dilute field resolved in r and t,
  the droplet's absorber growing with its own R(t), cavitation counted by Eq.
  [Cummulative_distribution] over the cell) with the uptake by the droplets that have not
  cavitated (``uptake=True``, :func:`~elastocav.reduced.dynamics.compute_held_material`): each
  sits where its Breakage ramp balances the local driving, so a rise of the driving by dP takes
  up :math:`\beta = m c_\mathrm{in} \langle dV/dP\rangle k_BT/c` times the material the dilute
  phase itself needs. This buffer stretches the cavitation window by 1 + beta: the 3D runs'
  windows (5-95 % of the cavitation times) are 1 + beta times the SI window at the points
  where beta is large (br14: beta 8.8, window 17x; br16 4.2, 6.9x; br32 3.6, 7.6x; br00 1.6,
  3.2x), and without the uptake the cell model is +13 to +80 % in n exactly there. The cell
  model's root: the n at which the cell sees one crossing at most (:func:`density_fast`).
* **[C2] The geometric constant.** 3D droplets are not at the centres of identical spheres: the
  regions they drain are random polyhedra, and the last crossings happen where they leave gaps.
  The cell's n is a fixed fraction of the 3D n,
  :math:`n = n_\mathrm{cell} / G` with G = :data:`CELL_GEOMETRY_FACTOR`, a pure number: it has no
  dimensionless group to depend on once the cell resolves the dynamics (the ratio of two ways of
  packing the same drained volume), capped at the bound min(m, n_thr) of the droplets whose
  threshold the quench reaches (where the thresholds, not depletion, limit n). Evidence: on the 16 single-rate Breakage fit points, over
  three decades of n and the design's whole range of alpha, eta/m, E, R_cav and D, the residuals
  of one constant have chi^2/dof = 0.55 against the 3D standard errors (no trend left).
* **[C3] What follows from n.** The final radius of the single-sink uptake [A4u] at this n (at the
  3D n it is within 1.4 % of the 3D radius at every Breakage point), several generations by
  [A7]'s split scaled to this n ([A5g]), and the polydispersity of Eqs. [A5e]-[A5p]
  (:func:`~elastocav.theory.absorber.prediction_at_densities`, as ``"free_growth"``). A law with
  one threshold for all droplets (Neo-Hookean) gives n = m, as every model.

``bench/cell_calibration.py`` fits G on the fit points of the reference ensemble and scores the
model on the test points (``bench/cell_calibration.md``); the form ([C1] with the uptake, one
constant) was chosen after the cell model's errors with and without the uptake had been seen at
eight points, six of them test points (the constant was fitted on fit points only).
"""

from __future__ import annotations

import math

from elastocav.parameters import Parameters
from elastocav.theory.cell import CELL_GEOMETRY_FACTOR, prediction_from_cell
from elastocav.theory.density import DensityPrediction, has_common_threshold

from .density import DEFAULT_N_CELLS, DEFAULT_RTOL
from .fast import density_fast

__all__ = [
    "CELL_GEOMETRY_FACTOR",
    "CELL_ROOT_XTOL",
    "cell_density",
    "predict_density_cell",
    "prediction_from_cell",
]

#: Tolerance of [C1]'s root in log n (0.1 % in n). The cell's own resolution error at the default
#: 24 cells, rtol 1e-3, is 0.75-2.3 % against 96 cells, rtol 1e-5, and G's fit error 1.7 %: a root
#: to the standard search's 1e-4 buys nothing, and 1e-3 saves half a cell run per call (mean runs
#: 4.56 -> 4.06 over the 34 single-rate ensemble points; n moves by 9.3e-4 at most, R by a third
#: of that). G was fitted at 1e-4 (``docs/beyond_si_theory.md``, "The buffered cell").
CELL_ROOT_XTOL = 1e-3


def cell_density(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    xtol: float = CELL_ROOT_XTOL,
) -> float:
    """n_cell of [C1] (1/um^3): the buffered cell's density by the fast path, its root to
    ``xtol`` in log n; for a law with one threshold (no ramp to buffer) the cell without uptake,
    which gives n = m."""
    uptake = params.material.cell_uptake
    return density_fast(params, n_cells=n_cells, rtol=rtol, uptake=uptake, xtol=xtol).n


def predict_density_cell(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    geometry_factor: float = CELL_GEOMETRY_FACTOR,
) -> DensityPrediction:
    """Model ``"cell"``: n = n_cell / G ([C1], [C2]) and what follows from it ([C3]).

    ``n_cells``, ``rtol``: the cell model's resolution (as :func:`density_fast`; G was fitted at
    the defaults). ``geometry_factor``: G (for the fit; default the fitted constant). Raises
    :class:`~elastocav.theory.NoCavitationError` when no droplet cavitates.
    """
    if not 0.0 < geometry_factor <= 1.0:
        raise ValueError(
            f"parameter geometry_factor={geometry_factor!r} outside the allowed range (0, 1]"
        )
    if has_common_threshold(params):
        return prediction_from_cell(params, math.nan, geometry_factor)
    return prediction_from_cell(
        params, cell_density(params, n_cells=n_cells, rtol=rtol), geometry_factor
    )
