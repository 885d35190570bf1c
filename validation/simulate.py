"""Run the 3D solver: build the problem, the stepper, the events and observers, call the loop.

The pieces: :mod:`~elastocav.validation.state` (what evolves), :mod:`~elastocav.validation.exchange`
(droplet-field fluxes), :mod:`~elastocav.validation.steppers` (one class per scheme),
:mod:`~elastocav.validation.loop` (the controller), :mod:`~elastocav.validation.events`
(nucleation, cavitation times) and :mod:`~elastocav.validation.observers` (progress, recorder,
checkpointer).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import os

import numpy as np

import elastocav
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.storage import remove_stale_temporaries
from elastocav.validation.config import SolverConfig
from elastocav.validation.droplets import Droplets
from elastocav.validation.events import CavitationClock, NucleationEvent
from elastocav.validation.grid import Box
from elastocav.validation.loop import LoopStatistics, run_time_loop
from elastocav.validation.nucleation import NucleationEvents
from elastocav.validation.observers import Checkpointer, ProgressObserver, Recorder, read_checkpoint
from elastocav.validation.results import SimulationResult
from elastocav.validation.state import DropletProblem, compute_material
from elastocav.validation.steppers import make_stepper

__all__ = ["compute_material", "simulate_droplets"]


def _config_dict(config: SolverConfig) -> dict:
    out = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        out[f.name] = v.value if isinstance(v, enum.Enum) else v
    return out


def simulate_droplets(
    params: Parameters,
    box: Box,
    droplets: Droplets,
    *,
    t_end: float,
    config: SolverConfig | None = None,
    save_times=None,
    field_times=(),
    protocol=None,
    c_initial: float | None = None,
    initial_radii=None,
    progress: bool | None = False,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_every: int = 1000,
    checkpoint_seconds: float | None = 60.0,
    resume: bool = False,
    max_steps: int | None = None,
    nucleation: NucleationEvents | None = None,
) -> SimulationResult:
    """Simulate immobile droplets growing in the dilute field of a 3D box (Eqs. [Phi_eq]-[quench]).

    Args:
        params: physical parameters.
        box: box and grid.
        droplets: positions and thresholds (:func:`~elastocav.validation.droplets.sample_droplets`).
        t_end: end time in s.
        config: numerical settings (default: fast integrator, sphere coupling).
        save_times: times (s) at which radii are recorded; default 51 equally spaced in [0, t_end].
        field_times: times (s) at which the field is stored.
        protocol: object with ``c_sat(t)``; default ``CoolingProtocol.from_parameters(params)``.
        c_initial: uniform initial concentration (1/nu); default c0 (the paper's c(x, 0) = c0).
        initial_radii: R_i(0) in um; default ell for all droplets (the paper's initial condition).
        progress: show a progress bar (None: when stderr is a terminal).
        checkpoint: HDF5 path of a checkpoint written every ``checkpoint_every`` steps, every
            ``checkpoint_seconds`` of wall time and at the end (also after Ctrl-C).
        checkpoint_every: steps between checkpoints.
        checkpoint_seconds: wall-time seconds between checkpoints (None: by steps only).
        resume: continue from ``checkpoint`` if the file exists (same answer as
            an uninterrupted run). Temporaries left by a writer that was killed are removed.
        max_steps: stop after this many steps (stop reason ``"max_steps"``).
        nucleation: droplets that appear during the run
            (:func:`~elastocav.validation.nucleation.sample_nucleation`); those after t_end are
            ignored. They follow the initial droplets in the result's arrays (radius 0 before
            their time; ``nucleation_times`` records when each appeared). The fast integrator
            restarts its step control (dt_initial) at each nucleation.

    Returns:
        :class:`~elastocav.validation.results.SimulationResult`.
    """
    config = SolverConfig() if config is None else config
    protocol = CoolingProtocol.from_parameters(params) if protocol is None else protocol
    if not (math.isfinite(t_end) and t_end >= 0):
        raise ValueError(f"parameter t_end={t_end!r} outside the allowed range: finite >= 0")
    if save_times is None:
        save_times = np.linspace(0.0, t_end, 51)
    save_times = np.unique(np.clip(np.asarray(save_times, dtype=float), 0.0, t_end))
    field_times = np.unique(np.clip(np.asarray(field_times, dtype=float), 0.0, t_end))
    problem = DropletProblem.build(params, box, droplets, protocol, t_end, nucleation)
    stepper = make_stepper(problem, config)
    recorder = Recorder(save_times, field_times, t_end)
    state = problem.initial_state(c_initial, initial_radii)
    stats = LoopStatistics()
    material0 = state.material(problem)
    if checkpoint is not None:
        remove_stale_temporaries(checkpoint)
    if resume and checkpoint is not None and os.path.exists(checkpoint):
        old, state, memory, stats = read_checkpoint(checkpoint)
        stepper.restore(memory)
        recorder.restore(old)
        material0 = old.diagnostics["material_initial"]
    nucleating = NucleationEvent(problem, state.t)
    # (state, stats, stop_reason) -> result: for the checkpointer and the end of the run
    result_of = functools.partial(_result, problem, config, recorder, nucleating, material0)

    label = f"simulate 3D ({config.integrator.value}, {len(problem.thresholds)} droplets)"
    observers = [ProgressObserver(t_end, enabled=progress, description=label), recorder]
    if checkpoint is not None:
        observers.append(
            Checkpointer(
                checkpoint,
                result_of,
                stepper,
                every_steps=checkpoint_every,
                every_seconds=checkpoint_seconds,
            )
        )
    outcome = run_time_loop(
        stepper,
        state,
        t_end=t_end,
        events=[nucleating, CavitationClock(params.R_cav)],
        observers=observers,
        max_steps=max_steps,
        statistics=stats,
    )
    return result_of(outcome.state, outcome.statistics, outcome.stop_reason)


def _result(problem, config, recorder, nucleating, material0, state, stats, stop_reason):
    """The :class:`SimulationResult` of a run (or of a checkpoint) at ``state``."""
    nucleation = problem.nucleation
    material = state.material(problem)
    diag = {
        "steps": stats.steps,
        "dt_min": stats.dt_min if math.isfinite(stats.dt_min) else None,
        "dt_max": stats.dt_max if stats.dt_max > 0 else None,
        "wall_time": stats.wall_time(),
        "seed": problem.seed,
        "stop_reason": stop_reason,
        "t": state.t,
        "material_initial": material0,
        "material_final": material,
        "conservation_error": abs(material - material0) / abs(material0) if material0 else 0.0,
        "integrator": config.integrator.value,
        "coupling": config.coupling.value,
        "version": elastocav.__version__,
        "nucleation_seed": None if nucleation is None else nucleation.seed,
        "nucleation_rate": None if nucleation is None else nucleation.rate,
        "nucleated": nucleating.nucleated,
    }
    n, N, T, F = problem.box.cells, problem.size, len(recorder.radii), len(recorder.fields)
    return SimulationResult(
        params=problem.params,
        box=problem.box,
        config=_config_dict(config),
        positions=problem.positions,
        thresholds=problem.thresholds,
        times=np.array(recorder.times_recorded, dtype=float),
        radii=np.array(recorder.radii, dtype=float).reshape(T, N),
        cavitation_times=state.cavitation_times.copy(),
        nucleation_times=problem.nucleation_times.copy(),
        field_times=np.array(recorder.field_times_recorded, dtype=float),
        fields=np.array(recorder.fields, dtype=float).reshape(F, n, n, n),
        diagnostics=diag,
    )
