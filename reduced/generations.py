"""Generations of cavitated droplets under a multi-rate cooling protocol (Fig. 5, SI Fig. [Triple_quench]).

Mean-field extension of the cell model
--------------------------------------
:func:`~elastocav.reduced.solve_density_dynamic` finds the density n at which a cell of volume 1/n,
around one cavitated droplet, sees at most one expected threshold crossing over the whole protocol.
Applied to the protocol *truncated at time T* the same condition gives the cumulative density of
droplets that have cavitated by T,

.. math::
    n_\\mathrm{tot}(T):\\quad \\max_{0\\le t\\le T} \\int_\\mathrm{cell} m\\,\\mathcal F\\bigl(c(r,t),
    t\\bigr)\\,dV = 1 ,

which is non-decreasing in T (the maximum over a longer interval is larger, and the left side
decreases with n). The cell run is causal, so ``n_tot(T)`` is computed from full-protocol runs by
reading the running maximum N_max at T; the steps land on every breakpoint, so this is the same
discretisation for all T and ``n_tot(t_final)`` is exactly the dynamic density. Segment k of the
protocol (rate alpha_k, ending at T_k) then carries the generation

.. math:: n_k = n_\\mathrm{tot}(T_k) - n_\\mathrm{tot}(T_{k-1}), \\qquad n_\\mathrm{tot}(0) = 0 .

As the SI argues (section "Temperature protocol changes"), the depleted profile around a cavitated
droplet scales with the rate (Eq. [phi_of_r]); a faster rate raises it above further thresholds and
``n_tot`` grows in that segment, while a slower one lowers it, N stays below its earlier maximum and
``n_tot`` stays put (no new generation: "lowering the cooling rate should merely slow down droplet
growth").

Approximations (beyond those of the cell model):

1. *One cell for all generations.* The cell of density ``n_tot(T_k)`` holds one droplet that
   cavitated at the first cavitation time, i.e. as if all droplets of generations 1..k had been
   depleting since then. Before generation k appears, only ``n_tot(T_{k-1})`` droplets deplete, so
   the cell overestimates the depletion in segment k and ``n_k`` (k >= 2) is rather a lower estimate.
   In the same picture the central droplet has the radius of an old droplet (an absorber larger
   than a fresh one), which acts the same way.
2. *Existence.* A generation is kept only where ``n_k`` exceeds the error bound
   ``|n_tot(T_k) - n'_tot(T_k)| + |n_tot(T_j) - n'_tot(T_j)| + 4 tol n_tot(T_k)``, with n' the root
   at half the cells and twice the time tolerance (the resolution error estimate of
   :func:`~elastocav.reduced.density_dynamic_details`), T_j the end of the last kept generation's
   segment and tol the root's precision in log n. A segment whose increment is within this bound
   adds none (its increment stays counted towards later segments).
3. *Cavitation times.* ``onset_times[k]``: for the first generation the cavitation time of the
   central droplet in the cell of density n_1; for later ones the first time after T_j at which the
   expected count in the cell of the previous density ``n_tot(T_j)`` exceeds its maximum up to T_j
   (the previous generations no longer suppress all crossings). ``completion_times[k]``: where the
   count in the cell of density ``n_tot(T_k)`` reaches its maximum, one, before T_k (the last
   crossing of the generation). All droplets of a generation start growing at its onset.
4. *Final radii.* All cavitated droplets take up all excess material and share it by a
   :class:`~elastocav.reduced.growth.SharingRule` (Eq. [Droplet_long_term_growth] generalised, see
   :mod:`elastocav.reduced.growth`); the balance holds to round-off by construction.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.optimize import brentq

import elastocav
from elastocav.errors import RunIncomplete
from elastocav.geometry import sphere_radius
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.results import Diagnostics, Result
from elastocav.storage import to_json_compatible

from .density import _LOG_N_XTOL, DEFAULT_N_CELLS, DEFAULT_RTOL, _check
from .fast import run_cell_fast
from .growth import SharingRule, compute_generation_volumes
from .simulate import max_density, simulate_cell
from .state import InnerBoundary

__all__ = ["GenerationsDiagnostics", "GenerationsResult", "solve_generations"]

_FLOOR_DECADES = 12  # search the cumulative density down to 1e-12 of the largest cell's


@dataclass(frozen=True, eq=False)
class GenerationsDiagnostics(Diagnostics):
    """Cost of :func:`solve_generations` (the same-named fields of :class:`GenerationsResult`)."""

    evaluations: int
    """Cell runs (both resolutions)."""
    wall_time: float
    """Wall-clock time, s."""

    UNITS: ClassVar[dict[str, str]] = {"evaluations": "1", "wall_time": "s"}


@dataclass(frozen=True, eq=False)
class GenerationsResult(Result):
    """Result of :func:`solve_generations` (a :class:`~elastocav.results.Result`).

    Per protocol segment k (rate alpha_k up to ``segment_ends[k]``), arrays ``(K,)``:
        segment_ends: T_k in s (the last is t_final).
        cumulative_densities: n_tot(T_k) in 1/um^3 (0 where nothing has crossed by T_k).
        cumulative_densities_coarse: the same at half the cells and twice the time tolerance.

    Per generation g (only those that exist), arrays ``(G,)``:
        segments: index k of the segment in which the generation cavitated.
        densities: n_g in 1/um^3; ``density_errors``: the error bound of approximation 2 (1/um^3).
        onset_times, completion_times: first and last crossing of the generation (s).
        final_radii: radius at t_final (um) by the sharing rule.

    Attributes:
        params: the physical parameters; sharing: the :class:`SharingRule` value;
            n_cells, rtol, inner, uptake: options of every cell run.
        balance_error: relative residual of the material balance of the final radii.
        t_final: end of the protocol (s); evaluations: cell runs; wall_time (s) (both also as
            the typed :attr:`diagnostics`); version.
    """

    kind = "elastocav.reduced.GenerationsResult"
    model = "reduced"
    diagnostics_type = GenerationsDiagnostics
    UNITS: ClassVar[dict[str, str]] = {
        "n_cells": "1",
        "rtol": "1",
        "segment_ends": "s",
        "cumulative_densities": "1/um^3",
        "cumulative_densities_coarse": "1/um^3",
        "segments": "1",
        "densities": "1/um^3",
        "density_errors": "1/um^3",
        "onset_times": "s",
        "completion_times": "s",
        "final_radii": "um",
        "balance_error": "1",
        "t_final": "s",
        "evaluations": "1",
        "wall_time": "s",
        "n_generations": "1",
    }

    params: Parameters
    sharing: str
    n_cells: int
    rtol: float
    inner: str
    uptake: bool
    segment_ends: np.ndarray
    cumulative_densities: np.ndarray
    cumulative_densities_coarse: np.ndarray
    segments: np.ndarray
    densities: np.ndarray
    density_errors: np.ndarray
    onset_times: np.ndarray
    completion_times: np.ndarray
    final_radii: np.ndarray
    balance_error: float
    t_final: float
    evaluations: int
    wall_time: float
    version: str

    @property
    def n_generations(self) -> int:
        """Number of generations that exist (G)."""
        return int(self.densities.size)

    @property
    def diagnostics(self) -> GenerationsDiagnostics:
        """The cost of the solve as one typed object."""
        return GenerationsDiagnostics(evaluations=self.evaluations, wall_time=self.wall_time)

    def _summary_quantities(self) -> dict[str, object]:
        total = float(self.densities.sum())
        mean = float(self.densities @ self.final_radii / total) if total > 0 else None
        return {
            "n": total,
            "R_mean": mean,  # mean radius over all generations' droplets
            "t_final": self.t_final,
            "balance_error": self.balance_error,
            "wall_time": self.wall_time,
            "n_generations": self.n_generations,
            "densities": self.densities,
            "final_radii": self.final_radii,
            "onset_times": self.onset_times,
        }

    def to_dict(self) -> dict[str, object]:
        """JSON-able dict: the fields (arrays as lists, NaN as None), ``n_generations``,
        ``parameters`` (:meth:`Parameters.to_dict`) and ``units`` (unit of each quantity)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "params"}
        out = {**out, "n_generations": self.n_generations, "parameters": self.params}
        return to_json_compatible({**out, "units": self._units_of(out)})


@dataclass(frozen=True)
class _Trace:
    """What the generations read of a cell run: times, N(t), its running maximum, t_cav."""

    times: np.ndarray
    N: np.ndarray
    N_max: np.ndarray
    t_cav: float


class _CellRuns:
    """Full-protocol cell runs at one resolution, cached by log n (the roots share bracket points).

    ``fast``: each run by :func:`~elastocav.reduced.fast.run_cell_fast` (the compiled field step
    and lean loop of the fast path: the same accepted and rejected steps as
    :func:`~elastocav.reduced.simulate_cell`, N(t) to round-off, tests/reduced/test_fast.py)
    instead of :func:`~elastocav.reduced.simulate_cell`."""

    def __init__(self, params, n_cells, rtol, inner, uptake, fast: bool = False) -> None:
        self._args = (params, n_cells, rtol, inner, uptake)
        self._fast = fast
        self._cache: dict[float, object] = {}
        self.calls = 0

    def run(self, log_n: float):
        if log_n not in self._cache:
            params, n_cells, rtol, inner, uptake = self._args
            self.calls += 1
            if self._fast:
                n = math.exp(log_n)
                res = run_cell_fast(params, n, n_cells=n_cells, rtol=rtol, uptake=uptake)
                if res.stop_reason != "t_end reached":  # as simulate_cell's RunIncomplete
                    raise RunIncomplete(
                        f"cell run at n = {n:.6g} 1/um^3 stopped: {res.stop_reason} "
                        f"(rtol={rtol!r})",
                        t=float(res.times[-1]),
                        t_end=params.t_final,
                    )
                self._cache[log_n] = _Trace(
                    res.times, res.N, np.maximum.accumulate(res.N), res.t_cav
                )
            else:
                self._cache[log_n] = simulate_cell(
                    params, math.exp(log_n), n_cells=n_cells, rtol=rtol, inner=inner, uptake=uptake
                )
        return self._cache[log_n]

    def crossings_by(self, log_n: float, T: float) -> float:
        """N_max at time T (the loop lands on the breakpoints, so this is a stored value)."""
        res = self.run(log_n)
        return float(np.interp(T, res.times, res.N_max))


def _cumulative_density(params: Parameters, runs: _CellRuns, T: float) -> float:
    """n_tot(T): root in log n of N_max(T) - 1; 0 if nothing crosses by T even in the largest cell."""

    def f(log_n: float) -> float:
        return runs.crossings_by(log_n, T) - 1.0

    hi = math.log(min(params.m, max_density(params)))
    if f(hi) >= 0.0:
        raise ValueError(
            f"no density with one crossing per cell by t = {T:.6g} s: even at n = "
            f"{math.exp(hi):.4g} 1/um^3 there are {f(hi) + 1:.4g} crossings; parameter "
            f"eta_over_m={params.eta_over_m:.4g} Pa um^3 must be larger"
        )
    floor = hi - _FLOOR_DECADES * math.log(10.0)
    lo = hi - math.log(10.0)
    while f(lo) <= 0.0:
        hi, lo = lo, lo - math.log(10.0)
        if lo < floor:
            return 0.0
    return math.exp(brentq(f, lo, hi, xtol=_LOG_N_XTOL, rtol=1e-12))


def _first_exceedance(times: np.ndarray, N: np.ndarray, after: float, level: float) -> float:
    """First time > ``after`` at which N passes ``level`` (linear between samples); NaN if never."""
    idx = np.nonzero((times > after) & (N > level))[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0 or times[i - 1] < after:
        return float(times[i])
    t0, t1, N0, N1 = times[i - 1], times[i], N[i - 1], N[i]
    return float(t0 + (t1 - t0) * (level - N0) / (N1 - N0))


def solve_generations(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    inner: InnerBoundary = InnerBoundary.MOVING,
    uptake: bool = False,
    sharing: SharingRule = SharingRule.DIFFUSION_LIMITED,
    fast: bool = False,
) -> GenerationsResult:
    """Densities, cavitation times and final radii of the generations of cavitated droplets.

    See the module docstring for the model and its approximations.

    Args:
        params: physical parameters (Breakage law); any cooling protocol (``rate_changes``).
        n_cells, rtol, inner, uptake: resolution, inner-boundary mode and uptake by small
            droplets of every cell run, as in :func:`~elastocav.reduced.solve_density_dynamic`.
        sharing: how the generations share the excess material (:class:`SharingRule`).
        fast: run the cells by the fast path (:func:`~elastocav.reduced.fast.run_cell_fast`,
            what the scene runner uses): the same model, step control and root searches, so the
            same generations to round-off of the cell runs (6e-11 measured), about 15x less CPU
            time (``bench/bench_reduced.md``, "Generations"); with ``uptake`` too (the fast path's
            uptake: the same runs, 3.7e-11 measured at 8 cells, 15x). Only the default inner
            boundary (``InnerBoundary.MOVING``), the one the fast path implements.

    Returns:
        A :class:`GenerationsResult`; for a single-rate protocol it has one generation whose density
        is :func:`~elastocav.reduced.solve_density_dynamic` (same settings).

    Raises:
        ValueError: for arguments outside their ranges, or when no density gives one crossing.
    """
    start = time.perf_counter()
    _check(params, n_cells, rtol)
    if fast and inner is not InnerBoundary.MOVING:
        raise ValueError(
            f"parameter fast=True with inner={inner.value!r}: the fast path runs the moving inner "
            "boundary only (use fast=False)"
        )
    if not isinstance(sharing, SharingRule):
        raise ValueError(f"parameter sharing={sharing!r}: must be a SharingRule member")
    protocol = CoolingProtocol.from_parameters(params)
    ends = protocol.breakpoints[0][1:]
    fine = _CellRuns(params, int(n_cells), rtol, inner, uptake, fast)
    coarse = _CellRuns(
        params, max(8, int(n_cells) // 2), min(2.0 * rtol, 0.05), inner, uptake, fast
    )
    n_tot = np.array([_cumulative_density(params, fine, T) for T in ends])
    n_tot_coarse = np.array([_cumulative_density(params, coarse, T) for T in ends])
    errors = np.abs(n_tot - n_tot_coarse)

    segments, dens, dens_err, onsets, completions = [], [], [], [], []
    j = None  # segment of the last kept generation
    for k, T in enumerate(ends):
        n_prev = 0.0 if j is None else n_tot[j]
        bound = errors[k] + (0.0 if j is None else errors[j]) + 4.0 * _LOG_N_XTOL * n_tot[k]
        if not n_tot[k] - n_prev > bound:
            continue
        run_k = fine.run(math.log(n_tot[k]))
        before = run_k.times <= T * (1 + 1e-12)
        completions.append(float(run_k.times[before][np.argmax(run_k.N[before])]))
        if j is None:
            onsets.append(float(run_k.t_cav))
        else:
            run_j = fine.run(math.log(n_prev))
            level = float(np.interp(ends[j], run_j.times, run_j.N_max))
            onset = _first_exceedance(run_j.times, run_j.N, ends[j], level)
            # the exceedance exists whenever n_k > 0 (N_max(T_k) > level at n_tot(T_j)); T_j is
            # the fallback should root noise put it outside the trace
            onsets.append(onset if math.isfinite(onset) else float(ends[j]))
        segments.append(k)
        dens.append(n_tot[k] - n_prev)
        dens_err.append(bound)
        j = k

    volumes, balance_error = compute_generation_volumes(
        dens,
        onsets,
        protocol.c_sat,
        protocol.t_final,
        c_in=params.c_in,
        R_cav=params.R_cav,
        rule=sharing,
    )
    return GenerationsResult(
        params=params,
        sharing=sharing.value,
        n_cells=int(n_cells),
        rtol=rtol,
        inner=inner.value,
        uptake=bool(uptake),
        segment_ends=np.asarray(ends, dtype=float),
        cumulative_densities=n_tot,
        cumulative_densities_coarse=n_tot_coarse,
        segments=np.asarray(segments, dtype=int),
        densities=np.asarray(dens, dtype=float),
        density_errors=np.asarray(dens_err, dtype=float),
        onset_times=np.asarray(onsets, dtype=float),
        completion_times=np.asarray(completions, dtype=float),
        final_radii=sphere_radius(volumes),
        balance_error=float(balance_error),
        t_final=protocol.t_final,
        evaluations=fine.calls + coarse.calls,
        wall_time=time.perf_counter() - start,
        version=elastocav.__version__,
    )
