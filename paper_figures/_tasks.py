"""Sweep task of the figure scripts: one 3D run of the paper's protocol, reduced to a JSON-able dict.

``Job("elastocav.paper_figures._tasks:simulate_density", params, seed, options={"box": L,
"grid_spacing": h})`` for :func:`elastocav.app.sweep.run_sweep`.
"""

from __future__ import annotations

import math

import numpy as np

from elastocav.parameters import Parameters
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics, cavitated_mask

__all__ = ["simulate_density"]


def simulate_density(
    params: Parameters,
    seed: int | None = None,
    *,
    box: float,
    grid_spacing: float,
    t_end_factor: float = 1.0,
    keep_history: bool = False,
    config: dict | None = None,
    periodic: bool = False,
) -> dict:
    """Droplets drawn with ``seed`` in a cube of side ``box`` (um) with no-flux walls (the paper's
    boundary; ``periodic``: periodic boundaries, the bulk without walls), simulated until
    ``t_end_factor * t_final`` with the default solver (etd2 integrator, sphere coupling) or the
    SolverConfig fields in ``config``.

    Returns count and density n of cavitated droplets (R > R_cav), their mean radius, standard
    deviation and polydispersity, their positions, radii and cavitation times, and diagnostics;
    with ``keep_history`` also the output times and the radii over time of the cavitated droplets.
    """
    geometry = Box(length=box, spacing=grid_spacing, periodic=periodic)
    droplets = sample_droplets(params, box, rng=seed)
    t_end = t_end_factor * params.t_final
    result = simulate_droplets(
        params,
        geometry,
        droplets,
        t_end=t_end,
        save_times=np.linspace(0.0, t_end, 61),
        config=None if config is None else SolverConfig(**config),
    )
    R = result.final_radii
    stats = DropletStatistics(params.R_cav, geometry.volume).compute(R)
    big = cavitated_mask(R, params.R_cav)
    out = {
        "count": stats.count,
        "n": stats.density,
        "mean_radius": stats.mean_radius,
        "std_radius": stats.std_radius,
        "polydispersity": stats.polydispersity,
        "nucleated": len(droplets),
        "positions": result.positions[big].tolist(),
        "radii": R[big].tolist(),
        "cavitation_times": result.cavitation_times[big].tolist(),
        "t_end": t_end,
        "box": box,
        "grid_spacing": grid_spacing,
        "periodic": periodic,
        "seed": droplets.seed,
        "wall_time": result.diagnostics["wall_time"],
        "conservation_error": result.diagnostics["conservation_error"],
        "stop_reason": result.diagnostics["stop_reason"],
        "steps": result.diagnostics["steps"],
        "config": result.config,
    }
    if keep_history:
        out["times"] = result.times.tolist()
        out["radii_history"] = result.radii[:, big].T.tolist()
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in out.items()}
