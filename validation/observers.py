"""Observers of the 3D loop on a schedule: progress bar, radius/field recorder, checkpointer.

Like py-pde's trackers, an observer says when it wants to be called: every k steps
(``every_steps``), every s seconds of wall time (``every_seconds``) and/or at simulated times the
loop must land on exactly (``times``). The loop (:mod:`~elastocav.validation.loop`) calls
``start`` once, ``observe`` after each completed step for which ``is_due`` is true, and ``finish``
once with the stop reason. Observers read the state; they never change it, so adding or removing
one leaves the numbers of a run unchanged.

Adding an observer is one subclass here (or in the caller's code) passed to the loop.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import h5py
import numpy as np

from elastocav.geometry import sphere_radius
from elastocav.progress import progress_bar
from elastocav.storage import write_hdf5_atomic
from elastocav.validation.loop import LoopStatistics
from elastocav.validation.results import SimulationResult
from elastocav.validation.state import DropletState

__all__ = ["Checkpointer", "Observer", "ProgressObserver", "Recorder", "read_checkpoint"]


class Observer:
    """Base class: the schedule (see the module docstring); subclasses override the hooks.

    Args:
        every_steps: call after every k-th step (None: not by steps).
        every_seconds: call when this much wall time has passed since the last call (None: not by
            wall time).
        times: simulated times (s) the loop lands on for this observer.
    """

    def __init__(
        self, *, every_steps: int | None = 1, every_seconds: float | None = None, times=()
    ):
        if every_steps is not None and every_steps < 1:
            raise ValueError(f"parameter every_steps={every_steps!r}: need an integer >= 1")
        if every_seconds is not None and not every_seconds > 0:
            raise ValueError(f"parameter every_seconds={every_seconds!r}: need > 0")
        self.every_steps, self.every_seconds = every_steps, every_seconds
        self._times = np.unique(np.asarray(times, dtype=float))
        self._last_call = time.monotonic()

    def times(self) -> np.ndarray:
        """Simulated times (s) the loop must land on exactly."""
        return self._times

    def is_due(self, state: DropletState, stats: LoopStatistics) -> bool:
        """Whether to call :meth:`observe` after this step."""
        if self.every_steps is not None and stats.steps % self.every_steps == 0:
            return True
        return (
            self.every_seconds is not None
            and time.monotonic() - self._last_call >= self.every_seconds
        )

    def start(self, state: DropletState, stats: LoopStatistics) -> None:
        """Called once before the first step (also on resume)."""

    def observe(self, state: DropletState, stats: LoopStatistics) -> None:
        """Called after a completed step when :meth:`is_due`."""

    def finish(self, state: DropletState, stats: LoopStatistics, stop_reason: str) -> None:
        """Called once when the loop stops (also after Ctrl-C)."""

    def _called(self) -> None:
        self._last_call = time.monotonic()


class ProgressObserver(Observer):
    """A progress bar over simulated time (:func:`elastocav.progress.progress_bar`).

    Args:
        t_end: end time in s.
        enabled: True/False, or None: on when stderr is a terminal.
        description: what is being done (shown before the bar).
    """

    def __init__(self, t_end: float, *, enabled: bool | None = None, description: str = "simulate"):
        super().__init__(every_steps=1)
        self.t_end, self.enabled, self.description = t_end, enabled, description
        self._bar = None

    def start(self, state, stats):
        self._bar = progress_bar(
            self.t_end, description=self.description, enabled=self.enabled, initial=state.t
        )
        self._shown = state.t

    def observe(self, state, stats):
        self._bar.update(state.t - self._shown)
        self._shown = state.t

    def finish(self, state, stats, stop_reason):
        if self._bar is not None:  # None: interrupted before start() was done
            self._bar.close()


class Recorder(Observer):
    """Radii at ``save_times`` and field snapshots at ``field_times`` (the loop lands on them).

    A record is one (time, values) pair appended in one call, so an interrupt cannot leave a time
    without its values; recording is idempotent (a time is recorded once), and ``finish`` after
    an interrupt records the last state if the interrupt skipped it (the checkpoint written then
    must hold every record up to its state: a resumed run does not go back to that time).
    """

    def __init__(self, save_times, field_times, t_end: float):
        save_times = np.asarray(save_times, dtype=float)
        field_times = np.asarray(field_times, dtype=float)
        super().__init__(every_steps=1, times=np.concatenate([save_times, field_times]))
        self.save_times, self.field_times = save_times, field_times
        self._atol = 1e-9 * max(1.0, t_end)
        self._radii: list[tuple[float, np.ndarray]] = []
        self._fields: list[tuple[float, np.ndarray]] = []

    @property
    def times_recorded(self) -> list[float]:
        return [t for t, _ in self._radii]

    @property
    def radii(self) -> list[np.ndarray]:
        return [r for _, r in self._radii]

    @property
    def field_times_recorded(self) -> list[float]:
        return [t for t, _ in self._fields]

    @property
    def fields(self) -> list[np.ndarray]:
        return [f for _, f in self._fields]

    def restore(self, result: SimulationResult) -> None:
        """Continue the records of a checkpointed result."""
        self._radii = list(zip(result.times, result.radii, strict=True))
        self._fields = list(zip(result.field_times, result.fields, strict=True))

    def start(self, state, stats):
        if stats.steps == 0:
            self.observe(state, stats)

    def observe(self, state, stats):
        t = state.t
        hit = np.isclose(self.save_times, t, rtol=0, atol=self._atol)
        if np.any(hit) and (not self._radii or t > self._radii[-1][0]):
            self._radii.append((t, sphere_radius(state.volumes)))
        hit = np.isclose(self.field_times, t, rtol=0, atol=self._atol)
        if np.any(hit) and (not self._fields or t > self._fields[-1][0]):
            self._fields.append((t, state.field.copy()))

    def finish(self, state, stats, stop_reason):
        if stop_reason == "interrupted":
            self.observe(state, stats)


class Checkpointer(Observer):
    """Writes a resumable checkpoint every k steps and every s seconds of wall time, and at the end.

    The file is the run's :class:`~elastocav.validation.results.SimulationResult` so far plus the
    group ``state``: datasets ``field``, ``volumes`` and the stepper's array memory (``q_last``),
    attributes ``t``, ``steps`` and the stepper's scalar memory (``dt_last``, ``dt_prev``; -1 for
    none). Writes are atomic (:func:`~elastocav.storage.write_hdf5_atomic`).

    Args:
        path: the checkpoint file.
        result_of: ``(state, stats, stop_reason) -> SimulationResult`` of the run so far.
        stepper: whose ``memory()`` is stored.
        every_steps, every_seconds: the schedule (see :class:`Observer`).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        result_of: Callable[[DropletState, LoopStatistics, str], SimulationResult],
        stepper,
        *,
        every_steps: int | None = 1000,
        every_seconds: float | None = 60.0,
    ):
        super().__init__(every_steps=every_steps, every_seconds=every_seconds)
        self.path, self.result_of, self.stepper = path, result_of, stepper
        self.written = 0

    def observe(self, state, stats):
        self._write(state, stats, "checkpoint")

    def finish(self, state, stats, stop_reason):
        self._write(state, stats, stop_reason)

    def _write(self, state, stats, stop_reason):
        result = self.result_of(state, stats, stop_reason)
        memory = self.stepper.memory()

        def writer(h5):
            result.write(h5)
            st = h5.create_group("state")
            st.create_dataset("field", data=state.field)
            st.create_dataset("volumes", data=state.volumes)
            st.attrs["t"] = state.t
            st.attrs["steps"] = stats.steps
            for key, value in memory.items():
                if isinstance(value, np.ndarray):
                    st.create_dataset(key, data=value)
                elif value is None or np.isscalar(value):
                    st.attrs[key] = -1.0 if value is None else float(value)

        write_hdf5_atomic(self.path, writer)
        self.written += 1
        self._called()


def read_checkpoint(path: str | os.PathLike):
    """``(result, state, memory, stats)`` stored by :class:`Checkpointer`."""
    with h5py.File(path, "r") as h5:
        old = SimulationResult.read(h5)
        st = h5["state"]
        state = DropletState(
            t=float(st.attrs["t"]),
            field=np.array(st["field"]),
            volumes=np.array(st["volumes"]),
            cavitation_times=np.array(old.cavitation_times, dtype=float),
        )
        memory = {k: np.array(st[k]) for k in st if k not in ("field", "volumes")}
        for key, value in st.attrs.items():
            if key not in ("t", "steps"):
                memory[key] = float(value) if value >= 0 else None
        steps = int(st.attrs["steps"])
    d = old.diagnostics
    stats = LoopStatistics(
        steps=steps,
        dt_min=d["dt_min"] or float("inf"),
        dt_max=d["dt_max"] or 0.0,
        wall_before=d["wall_time"],
    )
    return old, state, memory, stats
