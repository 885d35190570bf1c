"""Public entry point of the cell model: :func:`simulate_cell`."""

from __future__ import annotations

import math

import numpy as np

import elastocav
from elastocav.errors import RunIncomplete, RunInterrupted
from elastocav.geometry import cell_density, cell_radius
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol

from .loop import LoopSettings, run_time_loop
from .observers import ProgressObserver, SnapshotObserver, TraceObserver
from .result import CellResult
from .state import CellGeometry, InnerBoundary
from .stepper import CellStepper

__all__ = ["MIN_CELL_OVER_R_CAV", "max_density", "simulate_cell"]

#: Smallest allowed cell radius, in units of R_cav: the droplet must fit into the cell with room for
#: the depleted shell around it.
MIN_CELL_OVER_R_CAV = 1.5


def max_density(params: Parameters) -> float:
    """Largest density n (1/um^3) the cell model accepts: L = MIN_CELL_OVER_R_CAV * R_cav."""
    return float(cell_density(MIN_CELL_OVER_R_CAV * params.R_cav))


def check_uptake(params: Parameters, uptake: bool) -> None:
    """Refuse the uptake by sub-cavitation droplets for a law without its closed form."""
    if uptake and not params.material.cell_uptake:
        raise ValueError(
            f"parameter uptake=True: the held-material closed form is the Breakage ramp's; "
            f"pressure_law={params.material.name!r} has none (run with uptake=False)"
        )


def simulate_cell(
    params: Parameters,
    n: float,
    *,
    n_cells: int = 48,
    inner: InnerBoundary = InnerBoundary.MOVING,
    P_cav: float | None = None,
    t_end: float | None = None,
    snapshot_times=(),
    rtol: float = 1e-4,
    held_before_cavitation: bool = True,
    uptake: bool = False,
    progress: bool = False,
) -> CellResult:
    """Simulate one spherical cell of volume 1/n with a cavitating droplet at its centre.

    The dilute field obeys radial diffusion (Eq. [dilute_field_dynamics]) in ``R(t) < r < L`` (or
    ``R_cav < r < L`` with ``inner=InnerBoundary.FIXED_AT_R_CAV``), with no flux at r = L and c =
    c_eq(P(R), c_sat(t)) (Eq. [Phi_eq]) at the droplet, whose pressure follows the Breakage law (Eq.
    [Breakage_model]) with threshold ``P_cav`` until its radius passes R_cav and is P_inf after. The
    droplet absorbs exactly what leaves the field. Around it, the sub-cavitation droplets are a
    continuum of density m whose thresholds are distributed by Eq. [Cummulative_distribution];
    ``N(t)`` counts the expected number whose threshold is exceeded; they take up no material unless
    ``uptake`` is set. Initially c = c0 and R = ell.

    Args:
        params: physical parameters; any cooling protocol. The law (``params.material``) must
            support the ``"reduced"`` model (Breakage and Neo-Hookean do). Neo-Hookean: nothing
            breaks, the boundary follows Eq. [NeoHookean_model] before and after R passes R_cav,
            and every nucleated droplet grows (n = m, :mod:`elastocav.theory.neo_hookean`), so the
            cell of a Neo-Hookean run is the share 1/m of one droplet.
        n: density of cavitated droplets (1/um^3), 0 < n <= :func:`max_density`.
        n_cells: radial cells (>= 4) of the geometric grid.
        inner: inner-boundary mode.
        P_cav: the law's per-droplet parameter of the central droplet, default the lowest
            (Breakage: its threshold P_cav in Pa, above P_inf; Neo-Hookean: its mesh size ell_i
            in um).
        t_end: final time (s), default the end of the quench.
        snapshot_times: times (s) in [0, t_end] at which to store the profile c(r).
        rtol: local error per time step, relative to c and R, in (0, 0.1].
        held_before_cavitation: before cavitation the droplet sits at the mesh-held radius in
            equilibrium with the adjacent concentration and cavitates as soon as that concentration
            exceeds c_eq(P_cav) (default); ``False``: it follows Eq. [radial_dynamics] with the
            Breakage ramp (it lags behind by its relaxation time and cavitates later).
        uptake: (Breakage only) the sub-cavitation droplets take up material: each sits at its mesh-held radius
            in equilibrium with the local c, so the cell contents are c + h(c) with h from
            :func:`~elastocav.reduced.dynamics.compute_held_material` (default: they hold none,
            as in the SI theory).
        progress: show a tqdm progress bar.

    Returns:
        A :class:`CellResult`.

    Raises:
        ValueError: for arguments outside their ranges (the message names the argument).
        RunInterrupted: on Ctrl-C (a KeyboardInterrupt); ``.partial`` holds the run until then.
        RunIncomplete: when the time loop stops before t_end (step size underflow, e.g. for a
            ``rtol`` below round-off); ``.partial`` holds the run until then.
    """
    material = params.material
    material.require("reduced")  # UnsupportedModelError naming the models that can
    n_hi = max_density(params)
    if not (isinstance(n, (int, float)) and math.isfinite(n) and 0.0 < n <= n_hi):
        raise ValueError(
            f"parameter n={n!r} outside the allowed range (0, {n_hi:.6g}] 1/um^3 "
            f"(cell radius >= {MIN_CELL_OVER_R_CAV} R_cav)"
        )
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 4):
        raise ValueError(f"parameter n_cells={n_cells!r} outside the allowed range: integer >= 4")
    if not isinstance(inner, InnerBoundary):
        raise ValueError(f"parameter inner={inner!r}: must be an InnerBoundary member")
    P_cav = material.default_threshold() if P_cav is None else float(P_cav)
    allowed = material.threshold_error(P_cav)
    if allowed is not None:
        raise ValueError(f"parameter P_cav={P_cav!r} outside the allowed range {allowed}")
    check_uptake(params, uptake)
    protocol = CoolingProtocol.from_parameters(params)
    t_end = protocol.t_final if t_end is None else float(t_end)
    if not (math.isfinite(t_end) and t_end > 0.0):
        raise ValueError(f"parameter t_end={t_end!r} outside the allowed range (0, inf) s")
    snaps = np.asarray(snapshot_times, dtype=float).ravel()
    if np.any(~np.isfinite(snaps)) or np.any(snaps < 0.0) or np.any(snaps > t_end):
        raise ValueError(
            f"parameter snapshot_times={snapshot_times!r} outside the allowed range [0, {t_end}]"
        )
    if not (math.isfinite(rtol) and 0.0 < rtol <= 0.1):
        raise ValueError(f"parameter rtol={rtol!r} outside the allowed range (0, 0.1]")

    L = float(cell_radius(n))
    geometry = CellGeometry(L=L, n_cells=int(n_cells), inner=inner, R_cav=params.R_cav)
    stepper = CellStepper(
        params, protocol, geometry, P_cav, held=bool(held_before_cavitation), uptake=bool(uptake)
    )
    diffusion_time = L * L / params.D
    settings = LoopSettings(
        rtol=rtol,
        dt_initial=1e-3 * min(t_end, diffusion_time),
        dt_max=t_end / 50.0,
        dt_event=1e-5 * t_end,
        dt_after_cavitation=1e-3 * params.R_cav**2 / params.D,
    )
    trace, snapshots = TraceObserver(), SnapshotObserver(snaps)
    observers: tuple = (trace, snapshots)
    if progress:
        observers = (*observers, ProgressObserver(t_end))
    outcome = run_time_loop(stepper, stepper.initial_state(), t_end, settings, observers)

    material = np.asarray(trace.material)
    N = np.asarray(trace.N)
    S = len(snapshots.t)
    result = CellResult(
        params=params,
        n=float(n),
        L=L,
        n_cells=int(n_cells),
        inner=inner.value,
        P_cav=P_cav,
        rtol=rtol,
        held_before_cavitation=bool(held_before_cavitation),
        uptake=bool(uptake),
        times=np.asarray(trace.t),
        R=np.asarray(trace.R),
        N=N,
        N_max=np.maximum.accumulate(N),
        material=material,
        snapshot_times=np.asarray(snapshots.t),
        snapshot_r=np.asarray(snapshots.r).reshape(S, n_cells),
        snapshot_c=np.asarray(snapshots.c).reshape(S, n_cells),
        t_cav=float(outcome.state.t_cav),
        balance_error=float(np.max(np.abs(material - material[0])) / material[0]),
        droplet_mismatch=float(np.max(np.abs(trace.droplet_mismatch)) / material[0]),
        steps=outcome.steps,
        rejected=outcome.rejected,
        dt_min=float(outcome.dt_min),
        dt_max=float(outcome.dt_max),
        wall_time=outcome.wall_time,
        stop_reason=outcome.stop_reason,
        version=elastocav.__version__,
    )
    if not outcome.finished:
        _raise_unfinished(outcome, result, t_end, rtol)
    return result


def _raise_unfinished(outcome, result: CellResult, t_end: float, rtol: float) -> None:
    """An unfinished run is never returned as a result: raise with the partial one attached."""
    where = f"at t = {outcome.state.t:.6g} of {t_end:.6g} s (n = {result.n:.6g} 1/um^3)"
    if outcome.stop_reason == "interrupted":
        raise RunInterrupted(
            f"cell model interrupted {where}; the partial run is no result",
            partial=result,
            t=outcome.state.t,
            t_end=t_end,
        )
    raise RunIncomplete(
        f"cell model stopped {where}: {outcome.stop_reason}; parameter rtol={rtol!r} is probably "
        "below the round-off floor of this run (allowed range: (0, 0.1], and rtol >= 1e-11 finishes "
        "the paper's sets)",
        partial=result,
        t=outcome.state.t,
        t_end=t_end,
    )
