"""Sweep tasks of the reduced model: functions ``f(params, seed, **options) -> dict`` for
:mod:`elastocav.app.sweep` (``Job("elastocav.reduced.tasks:density_dynamic", params)``,
``Job("elastocav.reduced.tasks:generations", params)``)."""

from __future__ import annotations

import math

from elastocav.parameters import Parameters

from .density import DEFAULT_N_CELLS, DEFAULT_RTOL, density_dynamic_details
from .generations import solve_generations
from .growth import SharingRule
from .state import InnerBoundary

__all__ = ["density_dynamic", "generations"]


def _inner_mode(inner: str) -> InnerBoundary:
    try:
        return InnerBoundary(inner)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in InnerBoundary)
        raise ValueError(
            f"parameter inner={inner!r} outside the allowed values {allowed}"
        ) from None


def density_dynamic(
    params: Parameters,
    seed: int | None = None,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    inner: str = InnerBoundary.MOVING.value,
    uptake: bool = False,
) -> dict:
    """The dynamic density and its diagnostics as a JSON-able dict (``seed`` is unused: the cell
    model is deterministic). ``inner`` is an :class:`InnerBoundary` value (``"moving"`` or
    ``"fixed"``), a string so that the job's options stay JSON-able."""
    mode = _inner_mode(inner)
    d = density_dynamic_details(params, n_cells=n_cells, rtol=rtol, inner=mode, uptake=uptake)
    return {
        "n": d.n,
        "L": d.L,
        "t_bind": d.t_bind,
        "R_bind": d.R_bind,
        "t_cav": None if math.isnan(d.t_cav) else d.t_cav,
        "n_coarse": d.n_coarse,
        "error_estimate": d.error_estimate,
        "n_cells": d.n_cells,
        "rtol": d.rtol,
        "inner": mode.value,
        "uptake": bool(uptake),
        "evaluations": d.evaluations,
    }


def generations(
    params: Parameters,
    seed: int | None = None,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    inner: str = InnerBoundary.MOVING.value,
    uptake: bool = False,
    sharing: str = SharingRule.DIFFUSION_LIMITED.value,
) -> dict:
    """:func:`~elastocav.reduced.solve_generations` as a JSON-able dict
    (:meth:`GenerationsResult.to_dict` without the parameters, which the sweep stores itself);
    ``inner`` and ``sharing`` are enum values (strings), ``seed`` is unused."""
    try:
        rule = SharingRule(sharing)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in SharingRule)
        raise ValueError(
            f"parameter sharing={sharing!r} outside the allowed values {allowed}"
        ) from None
    result = solve_generations(
        params, n_cells=n_cells, rtol=rtol, inner=_inner_mode(inner), uptake=uptake, sharing=rule
    )
    out = result.to_dict()
    del out["parameters"]
    return out
