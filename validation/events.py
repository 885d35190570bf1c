"""Events of a 3D run: changes to the state at given times, applied by the loop after each step.

* :class:`NucleationEvent`: droplets appear at their nucleation times (the loop lands a step on
  each); a new droplet gets its radius and takes that material from the field through its kernel,
  so the total material stays conserved, and the stepper restarts its step control.
* :class:`CavitationClock`: records the first time each droplet's radius exceeds R_cav.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from elastocav.geometry import sphere_volume
from elastocav.validation.state import DropletProblem, DropletState

__all__ = ["CavitationClock", "NucleationEvent"]


class NucleationEvent:
    """Droplets of ``problem`` with a nucleation time appear at that time."""

    def __init__(self, problem: DropletProblem, t_start: float = 0.0):
        self.problem = problem
        self._times = problem.nucleation_times
        # not yet nucleated at t_start (times increase; NaN: present from the start)
        pending = np.flatnonzero(~np.isnan(self._times))
        self.pending = pending[self._times[pending] > t_start * (1 + 1e-12)]

    def times(self) -> np.ndarray:
        return self._times[self.problem.initial_count :]

    def memory(self) -> dict:
        """What :meth:`apply` changes, for the loop to undo an interrupted step (a checkpoint
        needs none of it: a resumed run rebuilds ``pending`` from its time)."""
        return {"pending": self.pending}

    def restore(self, memory: dict) -> None:
        """Inverse of :meth:`memory`."""
        self.pending = memory["pending"]

    @property
    def nucleated(self) -> int:
        """Droplets nucleated so far."""
        return self.problem.size - self.problem.initial_count - len(self.pending)

    def apply(self, state: DropletState, stepper) -> DropletState:
        pending, t = self.pending, state.t
        if not (len(pending) and self._times[pending[0]] <= t * (1 + 1e-12)):
            return state
        born = pending[self._times[pending] <= t * (1 + 1e-12)]
        p, V_nuc = self.problem.params, self.problem.nucleation_volume
        amounts = np.zeros(self.problem.size)
        amounts[born] = p.c_in * V_nuc
        field = stepper.remove_material(state.field, amounts)
        volumes = state.volumes.copy()
        volumes[born] = V_nuc
        stepper.restart()  # the new droplet has no flux history
        self.pending = pending[len(born) :]
        return replace(state, field=field, volumes=volumes)


class CavitationClock:
    """Sets ``cavitation_times[i]`` when droplet i first has R > R_cav (end of that step)."""

    def __init__(self, R_cav: float):
        self.V_cav = sphere_volume(R_cav)

    def apply(self, state: DropletState, stepper) -> DropletState:
        new = np.isnan(state.cavitation_times) & (state.volumes > self.V_cav)
        if not new.any():
            return state
        t_cav = state.cavitation_times.copy()
        t_cav[new] = state.t
        return replace(state, cavitation_times=t_cav)
