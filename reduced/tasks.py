"""Sweep tasks of the reduced model: functions ``f(params, seed, **options) -> dict`` for
:mod:`elastocav.sweep` (``Job("elastocav.reduced.tasks:density_dynamic", params)``)."""

from __future__ import annotations

import math

from elastocav.parameters import Parameters

from .density import DEFAULT_N_CELLS, DEFAULT_RTOL, density_dynamic_details
from .state import InnerBoundary

__all__ = ["density_dynamic"]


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
    try:
        mode = InnerBoundary(inner)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in InnerBoundary)
        raise ValueError(
            f"parameter inner={inner!r} outside the allowed values {allowed}"
        ) from None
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
