"""The menu of density models: ``predict_density(params, model=NAME)``.

``"si"`` (default) is the paper's SI theory (:func:`elastocav.theory.density.predict_density`,
:func:`~elastocav.theory.density.solve_density`); ``"absorber"`` evaluates the same
self-consistency around the grown absorber (:mod:`elastocav.theory.absorber`,
``docs/beyond_si_theory.md``), which predicts the converged 3D solver's n and final radius;
``"free_growth"`` the same with the absorber grown by diffusion-limited growth over the cavitation
window (Eq. [A2g]: no fitted constant in n), which also holds where the gap P_cav_min - P_inf is
large; ``"cell"`` the reduced cell model with the sub-cavitation droplets' uptake scaled by one
geometric constant (:mod:`elastocav.reduced.calibrated`; it runs the cell model's fast path, so
it is loaded on its first use and costs ~9-10 ms per call instead of 2-4 ms, plus ~0.8 s for
numba's kernels on the first call of a process).
"""

from __future__ import annotations

import sys

from elastocav.parameters import Parameters
from elastocav.theory import absorber, density

__all__ = ["DEFAULT_DENSITY_MODEL", "DENSITY_MODELS", "predict_density"]

#: Names accepted by :func:`predict_density` (and ``elastocav density --density-model``).
DENSITY_MODELS = ("si", "absorber", "free_growth", "cell")
#: The paper's theory stays the default.
DEFAULT_DENSITY_MODEL = "si"

_PREDICTORS = {
    "si": density.predict_density,
    "absorber": absorber.predict_density_absorber,
    "free_growth": absorber.predict_density_free_growth,
}
#: Models of another layer, loaded by the module's __getattr__ on their first use.
_LAZY = {"cell": "predict_density_cell"}


def __getattr__(name: str):
    # lazy: model "cell" runs the reduced cell model (and numba); loaded only when asked for
    if name == "predict_density_cell":
        from elastocav.reduced.calibrated import predict_density_cell

        return predict_density_cell
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def predict_density(
    params: Parameters, model: str = DEFAULT_DENSITY_MODEL
) -> density.DensityPrediction:
    """Density n of cavitated droplets and what follows from it, by the density model ``model``.

    Args:
        params: the parameter set.
        model: one of :data:`DENSITY_MODELS`: ``"si"`` (the SI theory, default), ``"absorber"``
            (the grown-absorber self-consistency, calibrated against the 3D reference ensemble),
            ``"free_growth"`` (its absorber from diffusion-limited growth, Eq. [A2g]) or
            ``"cell"`` (the buffered cell model over one geometric constant, Eqs. [C1]-[C3]).

    Returns:
        :class:`~elastocav.theory.DensityPrediction` (same fields for every model).
    """
    try:
        predictor = (
            getattr(sys.modules[__name__], _LAZY[model]) if model in _LAZY else _PREDICTORS[model]
        )
    except (KeyError, TypeError):
        raise ValueError(
            f"parameter model={model!r} outside the allowed range: one of {', '.join(DENSITY_MODELS)}"
        ) from None
    return predictor(params)
