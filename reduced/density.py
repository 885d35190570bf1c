"""Density of cavitated droplets from the dynamic cell model.

The SI theory (section "Theoretical estimation of cavitated droplet density n") evaluates the
self-consistency condition "exactly one further droplet cavitates in the volume 1/n" on a steady
profile at one estimated time. Here the same condition is evaluated on the simulated cell: n is the
density for which the largest expected number of threshold crossings over the whole protocol is one,

.. math::
    \\max_{0\\le t\\le t_\\mathrm{final}} \\int_{\\mathrm{cell}}
    m\\,\\mathcal F\\bigl(c(r,t), t\\bigr)\\,dV = 1 .

The left side decreases with n (a smaller cell is depleted faster and holds fewer droplets) and is
at most m/n (F <= 1), so the root lies below n = m.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from elastocav.errors import RunIncomplete, RunInterrupted
from elastocav.parameters import Parameters
from elastocav.progress import progress_bar
from elastocav.theory.density import check_cavitation_possible

from .simulate import max_density, simulate_cell
from .state import InnerBoundary

__all__ = ["DensityDetails", "density_dynamic_details", "solve_density_dynamic"]

#: Radial cells and time tolerance used by default (see bench/bench_reduced.py: within 1% of the
#: converged density).
DEFAULT_N_CELLS = 24
DEFAULT_RTOL = 1e-3
_LOG_N_XTOL = 1e-4  # relative precision of the root in n, far below the discretisation error


@dataclass(frozen=True)
class DensityDetails:
    """Result of :func:`density_dynamic_details`.

    Attributes:
        n: density of cavitated droplets (1/um^3).
        L: cell radius (um).
        t_bind: time (s) at which the expected number of crossings is largest (where the
            constraint binds).
        r, c: profile at ``t_bind`` at the root: cell centres (um) and concentrations (1/nu).
        R_bind: droplet radius at t_bind (um); t_cav: cavitation time of the central droplet (s).
        n_cells, rtol: resolution used.
        n_coarse: the root on a grid with half the cells and twice the time tolerance.
        error_estimate: ``|n - n_coarse| / n`` (an upper estimate of the relative discretisation error).
        evaluations: cell simulations run for the fine root; wall_time: total wall time (s).
    """

    n: float
    L: float
    t_bind: float
    r: np.ndarray
    c: np.ndarray
    R_bind: float
    t_cav: float
    n_cells: int
    rtol: float
    n_coarse: float
    error_estimate: float
    evaluations: int
    wall_time: float


def _check(params: Parameters, n_cells: int, rtol: float) -> None:
    check_cavitation_possible(params)  # NoCavitationError: n = 0, nothing to solve for
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 8):
        raise ValueError(f"parameter n_cells={n_cells!r} outside the allowed range: integer >= 8")
    if not (math.isfinite(rtol) and 0.0 < rtol <= 0.05):
        raise ValueError(f"parameter rtol={rtol!r} outside the allowed range (0, 0.05]")


def _max_crossings(
    params: Parameters, n: float, n_cells: int, rtol: float, inner: InnerBoundary, uptake: bool
) -> float:
    run = simulate_cell(params, n, n_cells=n_cells, rtol=rtol, inner=inner, uptake=uptake)
    return float(run.N_max[-1])


def _root(
    params: Parameters,
    n_cells: int,
    rtol: float,
    inner: InnerBoundary,
    uptake: bool,
    progress: bool,
) -> tuple[float, int]:
    """Root in log n of max_t N - 1; returns (n, number of simulations)."""
    calls = 0
    bar = None
    if progress:
        # a root search has no known length: the bar counts cell runs (brentq stops when done)
        bar = progress_bar(
            None, description=f"root search for n ({n_cells} cells)", unit="cell runs", enabled=True
        )

    def f(log_n):
        nonlocal calls
        calls += 1
        value = _max_crossings(params, math.exp(log_n), n_cells, rtol, inner, uptake) - 1.0
        if bar is not None:
            bar.update(1)
        return value

    try:
        return _bracket_and_solve(params, f), calls
    except KeyboardInterrupt as err:  # RunInterrupted from a cell run, or Ctrl-C between runs
        raise RunInterrupted(
            f"dynamic density search interrupted after {calls} cell runs; no density was found "
            f"({err})"
        ) from err
    except RunIncomplete as err:
        raise RunIncomplete(
            f"dynamic density search: a cell run did not finish, so no density was found: {err}",
            partial=err.partial,
            t=err.t,
            t_end=err.t_end,
        ) from err
    finally:
        if bar is not None:
            bar.close()


def _bracket_and_solve(params: Parameters, f) -> float:
    """Bracket the root of ``f`` (a function of log n) below min(m, n_max) and solve with brentq."""

    n_hi = min(params.m, max_density(params))
    f_hi = f(math.log(n_hi))
    if f_hi >= 0.0:
        raise ValueError(
            f"no density with one crossing per cell: even at n = {n_hi:.4g} 1/um^3 (the smallest "
            f"cell allowed, or n = m) there are {f_hi + 1:.4g} crossings; parameter eta_over_m="
            f"{params.eta_over_m:.4g} Pa um^3 must be larger (allowed range: where this count "
            "is < 1)"
        )
    hi = math.log(n_hi)
    lo = hi - math.log(10.0)
    f_lo = f(lo)
    floor = math.log(n_hi) - 12.0 * math.log(10.0)
    while f_lo <= 0.0:
        hi, f_hi = lo, f_lo
        lo -= math.log(10.0)
        if lo < floor:
            raise ValueError(
                f"no density with one crossing per cell above n = {math.exp(floor):.3g} 1/um^3; "
                f"parameter eta_over_m={params.eta_over_m:.4g} Pa um^3 must be smaller"
            )
        f_lo = f(lo)
    return math.exp(brentq(f, lo, hi, xtol=_LOG_N_XTOL, rtol=1e-12))


def solve_density_dynamic(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    inner: InnerBoundary = InnerBoundary.MOVING,
    uptake: bool = False,
    progress: bool = False,
) -> float:
    """Density n (1/um^3) of cavitated droplets at which the cell sees one crossing at most.

    See the module docstring.

    Args:
        params: physical parameters (Breakage law, any cooling protocol).
        n_cells, rtol, inner, uptake: resolution, inner-boundary mode and uptake by small
            droplets of every cell run, as in :func:`~elastocav.reduced.simulate_cell`
            (``n_cells >= 8``, ``0 < rtol <= 0.05``).
        progress: show a tqdm bar counting the cell runs of the root search.

    Raises:
        NoCavitationError: when even the softest droplet never cavitates (n = 0).
        ValueError: for arguments outside their ranges, or when no density in (0, min(m, n_max)]
            gives exactly one crossing.
        RunInterrupted: on Ctrl-C during the search (no density is returned).
        RunIncomplete: when a cell run stops before the end of the quench (no density is
            returned; ``.partial`` is that run).
    """
    _check(params, n_cells, rtol)
    return _root(params, n_cells, rtol, inner, uptake, progress)[0]


def density_dynamic_details(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    inner: InnerBoundary = InnerBoundary.MOVING,
    uptake: bool = False,
    progress: bool = False,
) -> DensityDetails:
    """:func:`solve_density_dynamic` with the binding time, the profile then and an error estimate.

    The error estimate repeats the root with ``n_cells // 2`` cells and ``2 rtol``; for a scheme
    that converges, the difference bounds the error of the coarse root and overestimates that of the
    fine one.
    """
    start = time.perf_counter()
    _check(params, n_cells, rtol)
    n, calls = _root(params, n_cells, rtol, inner, uptake, progress)
    coarse_cells = max(8, n_cells // 2)
    n_coarse, _ = _root(params, coarse_cells, min(2.0 * rtol, 0.05), inner, uptake, progress)
    run = simulate_cell(params, n, n_cells=n_cells, rtol=rtol, inner=inner, uptake=uptake)
    k = int(np.argmax(run.N))
    t_bind = float(run.times[k])
    snap = simulate_cell(
        params,
        n,
        n_cells=n_cells,
        rtol=rtol,
        inner=inner,
        uptake=uptake,
        snapshot_times=[t_bind],
        t_end=max(t_bind, 1e-9 * run.times[-1]),
    )
    return DensityDetails(
        n=n,
        L=run.L,
        t_bind=t_bind,
        r=snap.snapshot_r[-1],
        c=snap.snapshot_c[-1],
        R_bind=float(run.R[k]),
        t_cav=run.t_cav,
        n_cells=int(n_cells),
        rtol=rtol,
        n_coarse=n_coarse,
        error_estimate=abs(n - n_coarse) / n,
        evaluations=calls,
        wall_time=time.perf_counter() - start,
    )
