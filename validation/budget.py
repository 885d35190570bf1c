"""What a 3D run will cost, estimated before anything is allocated (issue 12: refuse what cannot run).

:func:`estimate_memory` -- peak memory of :func:`~elastocav.validation.simulate_droplets` in
bytes; :func:`minimum_steps` -- a lower bound on its number of time steps. Both are pure functions
of the settings, so a caller (the ``elastocav simulate`` command) can refuse a run that would not
fit in memory or not finish, and say why, before the first array exists.

The memory model is measured, not derived: with ``tracemalloc`` on the Fig. 2 Breakage set
(fast integrator, sphere coupling, t_end = 100 s; loaded 2-core machine, 2026-12-15) the peak was
66, 71, 77 and 61 doubles per grid cell for (box, h) = (40, 2), (80, 2), (80, 4), (40, 1) um with
10-96 droplets, and 96 droplets cost 0.7 MB more than 10 at the same 8000 cells (about 8 kB
each). :data:`BYTES_PER_CELL` and :data:`BYTES_PER_DROPLET` round these up, so the estimate is an
upper estimate of the measured peak (``tests/validation/test_budget.py`` checks that it brackets a
measured peak within a factor 2). Not counted: what a process pays once, before any run --
Python, numpy/scipy and, when installed, numba with its compiled kernels (about 0.1 GiB of
resident memory in all, 18 MB of it Python objects that tracemalloc sees on the first run).
"""

from __future__ import annotations

import math

from elastocav.parameters import Parameters

__all__ = ["BYTES_PER_CELL", "BYTES_PER_DROPLET", "estimate_memory", "minimum_steps"]

#: Peak bytes per grid cell (field, its copies in the step and the spectral propagator): 80 doubles,
#: above the measured 61-77.
BYTES_PER_CELL = 80 * 8
#: Peak bytes per droplet (positions, thresholds, coupling stencil, records): above the measured ~8 kB.
BYTES_PER_DROPLET = 10_000
#: Bytes per recorded radius (one double per droplet and save time).
BYTES_PER_RECORD = 8


def estimate_memory(
    params: Parameters,
    box_length: float,
    grid_spacing: float,
    *,
    t_end: float,
    nucleation_rate: float | None = None,
    initial_droplets: bool = True,
    save_times: int = 51,
) -> float:
    """Upper estimate of the peak memory of a 3D run, in bytes (a float: it may exceed any int64).

    Args:
        params: physical parameters (``m`` sets the expected number of initial droplets).
        box_length, grid_spacing: box side L and grid spacing h in um.
        t_end: end time in s (with ``nucleation_rate``: the expected number of nucleated droplets
            is rate * t_end).
        nucleation_rate: droplets nucleating per second in the whole box, or None.
        initial_droplets: False for a run that starts without droplets.
        save_times: number of times the radii are recorded.
    """
    cells = (box_length / grid_spacing) ** 3
    droplets = params.m * box_length**3 if initial_droplets else 0.0
    if nucleation_rate is not None:
        droplets += nucleation_rate * t_end
    return cells * BYTES_PER_CELL + droplets * (BYTES_PER_DROPLET + save_times * BYTES_PER_RECORD)


def minimum_steps(
    params: Parameters,
    grid_spacing: float,
    *,
    t_end: float,
    explicit: bool = False,
    dt_max: float = 2.0,
) -> float:
    """A lower bound on the number of time steps of a run to ``t_end`` (s).

    The fast integrator takes steps of at most ``dt_max`` (SolverConfig.dt_max); the explicit one
    at most the stability limit h^2 / (6 D) of forward Euler on the 7-point Laplacian.
    """
    dt = min(dt_max, grid_spacing**2 / (6.0 * params.D)) if explicit else dt_max
    return math.ceil(t_end / dt) if math.isfinite(t_end / dt) else math.inf
