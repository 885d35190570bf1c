"""Sweep tasks of the theory: functions ``f(params, seed, **options) -> dict`` for :mod:`elastocav.app.sweep`."""

from __future__ import annotations

from elastocav.parameters import Parameters
from elastocav.theory.density import predict_density, solve_density

__all__ = ["density"]


def density(
    params: Parameters, seed: int | None = None, *, linear_distribution: bool = False
) -> dict:
    """The SI prediction for ``params`` as a dict (``seed`` is unused: the theory is deterministic)."""
    if linear_distribution:
        return {"n": solve_density(params, linear_distribution=True)}
    return predict_density(params).as_dict()
