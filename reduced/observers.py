"""Observers called by the time loop after every accepted step: trace, snapshots, progress bar."""

from __future__ import annotations

import numpy as np

from elastocav.geometry import sphere_volume
from elastocav.progress import progress_bar

from .dynamics import compute_crossings
from .grid import compute_centres, compute_shell_volumes

__all__ = ["ProgressObserver", "SnapshotObserver", "TraceObserver"]


class TraceObserver:
    """Records t, R, expected crossings N(t) and the total material after every step."""

    def __init__(self) -> None:
        self.t: list[float] = []
        self.R: list[float] = []
        self.N: list[float] = []
        self.material: list[float] = []
        self.droplet_mismatch: list[float] = []

    def observe(self, state, stepper) -> None:
        p = stepper.params
        faces = stepper.faces(state)
        volumes = compute_shell_volumes(faces)
        c_sat = float(stepper.protocol.c_sat(state.t))
        self.t.append(state.t)
        self.R.append(state.R)
        self.N.append(compute_crossings(state.c, volumes, c_sat, p))
        self.material.append(stepper.field_material(state) + state.droplet_material)
        geometric = p.c_in * float(sphere_volume(state.R))
        self.droplet_mismatch.append(state.droplet_material - geometric)


class SnapshotObserver:
    """Stores (r, c) at the requested times (the loop lands on them exactly)."""

    def __init__(self, times) -> None:
        self._times = np.unique(np.asarray(times, dtype=float))
        self.t: list[float] = []
        self.r: list[np.ndarray] = []
        self.c: list[np.ndarray] = []

    def times(self) -> np.ndarray:
        return self._times

    def observe(self, state, stepper) -> None:
        if np.any(np.isclose(state.t, self._times, rtol=1e-12, atol=0.0)) or (
            state.t == 0.0 and np.any(self._times == 0.0)
        ):
            self.t.append(state.t)
            self.r.append(compute_centres(stepper.faces(state)))
            self.c.append(state.c.copy())


class ProgressObserver:
    """A tqdm progress bar over simulated time."""

    def __init__(self, t_end: float, desc: str = "cell") -> None:
        self._bar = progress_bar(float(t_end), description=desc, unit="s", enabled=True)
        self._last = 0.0

    def observe(self, state, stepper) -> None:
        self._bar.update(state.t - self._last)
        self._last = state.t

    def finish(self) -> None:
        self._bar.close()
