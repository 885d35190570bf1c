"""The time loop of the 3D solver: a controller that knows no scheme.

Modelled on py-pde's ``Controller``: the loop asks the stepper (:mod:`~elastocav.validation.steppers`)
for a step, shortens it to land exactly on the next time that an observer or an event asks for,
advances (a stepper with error control may take less than asked), applies the events due (droplets nucleating, cavitation clocks), checks the state is
finite and calls the observers whose schedule is due (:mod:`~elastocav.validation.observers`). It
stops at t_end, after ``max_steps`` or on a non-finite state; Ctrl-C (KeyboardInterrupt, also when it
surfaces from a compiled call as a SystemError: :func:`elastocav.errors.is_interrupt`) stops it
cleanly with the last completed state and stop reason ``"interrupted"``. The observers' ``finish``
runs in every case (a checkpointer writes the final state there).

A step is a transaction. The stepper's step-control memory, the statistics and the events' own
state change during a step (the stepper updates its memory when an attempt is accepted, a
nucleation restarts it), and the new state replaces the old one only at the step's end; an
interrupt can land anywhere in between. So before each step the loop takes the stepper's
``memory()`` (and that of every event that has one) and the statistics, and an interrupt before
the new state is in place puts them back with ``restore``: the checkpoint written in ``finish``
then pairs the last completed state with the memory that belongs to it, and a resumed run repeats
the uninterrupted one bit for bit wherever the interrupt landed (it used to fail when the
interrupt came after the stepper had accepted its step but before the loop had the new state: 1
in 5-8 interrupted ``elastocav simulate`` runs, tests/validation/test_interrupt_anywhere.py). The
memory is taken by reference: a stepper never changes the arrays of its memory in place.
Observers run after the step is in place; one that an interrupt skips is made good in its
``finish`` (the recorder records the last state there if it was due).

Events are objects with ``times()`` (times to land on) and ``apply(state, stepper) -> state``,
called after every completed step, and ``memory()`` / ``restore(memory)`` where they keep state of
their own; observers derive from :class:`~elastocav.validation.observers.Observer`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from elastocav.errors import is_interrupt
from elastocav.validation.state import DropletState

__all__ = ["LoopOutcome", "LoopStatistics", "run_time_loop"]


@dataclass
class LoopStatistics:
    """Step count, step-size range and wall time of a run (carried over on resume)."""

    steps: int = 0
    dt_min: float = math.inf
    dt_max: float = 0.0
    wall_before: float = 0.0
    """Wall time (s) of the runs before a resume."""
    started: float = field(default_factory=time.perf_counter)

    def wall_time(self) -> float:
        """Wall time (s) of the run so far, earlier parts included."""
        return self.wall_before + time.perf_counter() - self.started


@dataclass(frozen=True)
class LoopOutcome:
    """Final state, why the loop stopped and its statistics."""

    state: DropletState
    stop_reason: str
    """``"t_end"``, ``"max_steps"``, ``"nonfinite"`` or ``"interrupted"``."""
    statistics: LoopStatistics


def _landing_times(t_end: float, sources) -> np.ndarray:
    parts = [np.asarray(s.times(), dtype=float) for s in sources if hasattr(s, "times")]
    return np.unique(np.concatenate([*parts, [t_end]]))


def run_time_loop(
    stepper,
    state: DropletState,
    *,
    t_end: float,
    events=(),
    observers=(),
    max_steps: int | None = None,
    statistics: LoopStatistics | None = None,
) -> LoopOutcome:
    """Advance ``state`` to ``t_end`` (see the module docstring)."""
    stats = LoopStatistics() if statistics is None else statistics
    stops = _landing_times(t_end, [*events, *observers])
    keeping = [e for e in events if hasattr(e, "memory")]  # events with state of their own
    stop_reason = "t_end"
    before = None  # the memory before the step in progress (module docstring)
    try:
        for obs in observers:
            obs.start(state, stats)
        stats.started = time.perf_counter()
        while state.t < t_end * (1 - 1e-12):
            if max_steps is not None and stats.steps >= max_steps:
                stop_reason = "max_steps"
                break
            before = (
                stepper.memory(),
                [e.memory() for e in keeping],
                (stats.steps, stats.dt_min, stats.dt_max),
            )
            t = state.t
            dt = stepper.propose_dt(state)
            next_stop = float(stops[np.searchsorted(stops, t * (1 + 1e-12) + 1e-12, side="right")])
            hit = t + dt >= next_stop * (1 - 1e-12)
            step_dt = next_stop - t if hit else dt
            new_field, new_volumes, dt_taken = stepper.advance(state, step_dt)
            if dt_taken < step_dt:  # the stepper's error control took a shorter step
                hit, step_dt = False, dt_taken
            new = DropletState(
                t=next_stop if hit else t + step_dt,
                field=new_field,
                volumes=new_volumes,
                cavitation_times=state.cavitation_times,
            )
            stats.steps += 1
            stats.dt_min, stats.dt_max = min(stats.dt_min, step_dt), max(stats.dt_max, step_dt)
            for event in events:
                new = event.apply(new, stepper)
            state, before = new, None  # the step is complete (one statement: no interrupt between)
            if not state.is_finite():
                stop_reason = "nonfinite"
                break
            for obs in observers:
                if obs.is_due(state, stats):
                    obs.observe(state, stats)
    except KeyboardInterrupt:
        stop_reason = "interrupted"
    except SystemError as err:  # Ctrl-C inside a compiled call (elastocav.errors.is_interrupt)
        if not is_interrupt(err):
            raise
        stop_reason = "interrupted"
    if stop_reason == "interrupted" and before is not None:  # inside a step: undo its changes
        memory, event_memory, (stats.steps, stats.dt_min, stats.dt_max) = before
        stepper.restore(memory)
        for event, kept in zip(keeping, event_memory, strict=True):
            event.restore(kept)
    for obs in observers:
        obs.finish(state, stats, stop_reason)
    return LoopOutcome(state, stop_reason, stats)
