"""What the 3D solver evolves (the state) and what stays fixed during a run (the problem).

Schema of :class:`DropletState` (every array float64):

* ``t``: time in s;
* ``field`` (n, n, n): dilute concentration c_j in 1/nu, cell j centred at (j + 1/2) h;
* ``volumes`` (N,): droplet volumes V_i in um^3; V = 0 marks padding (a droplet that has not
  nucleated yet), an active droplet keeps V >= V_min > 0;
* ``cavitation_times`` (N,): first time in s at which R_i > R_cav (end of that step), NaN before.

Schema of :class:`DropletProblem`: ``positions`` (N, 3) in um, ``thresholds`` (N,) (P_cav^(i) in Pa
or ell_i in um, see :mod:`~elastocav.validation.droplets`), ``nucleation_times`` (N,) in s (NaN:
present from the start; the nucleated droplets follow the initial ones, in time order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from elastocav.geometry import sphere_volume
from elastocav.parameters import Parameters
from elastocav.validation.droplets import Droplets
from elastocav.validation.grid import Box
from elastocav.validation.nucleation import NucleationEvents

__all__ = ["DropletProblem", "DropletState", "compute_material"]


def compute_material(field: np.ndarray, volumes: np.ndarray, box: Box, c_in: float) -> float:
    """Total droplet material: sum_j c_j h^3 + c_in sum_i V_i (in units of nu^-1 um^3)."""
    return float(np.sum(field) * box.cell_volume + c_in * np.sum(volumes))


@dataclass(frozen=True, eq=False)
class DropletProblem:
    """Everything a run keeps fixed: parameters, box, droplet sites and thresholds, protocol."""

    params: Parameters
    box: Box
    positions: np.ndarray
    thresholds: np.ndarray
    nucleation_times: np.ndarray
    protocol: object
    """Object with ``c_sat(t)`` (e.g. :class:`~elastocav.protocols.CoolingProtocol`)."""
    initial_count: int
    """N0: droplets present from the start (the first N0 entries)."""
    nucleation_volume: float = 0.0
    """Volume (um^3) a nucleated droplet appears with."""
    seed: int | None = None
    nucleation: NucleationEvents | None = None

    @classmethod
    def build(
        cls,
        params: Parameters,
        box: Box,
        droplets: Droplets,
        protocol,
        t_end: float,
        nucleation: NucleationEvents | None = None,
    ) -> DropletProblem:
        """Initial droplets followed by those nucleating in (0, t_end] (later events are dropped)."""
        N0 = len(droplets)
        if nucleation is None:
            return cls(
                params=params,
                box=box,
                positions=droplets.positions,
                thresholds=droplets.thresholds,
                nucleation_times=np.full(N0, np.nan),
                protocol=protocol,
                initial_count=N0,
                seed=droplets.seed,
            )
        late = nucleation.times <= t_end
        return cls(
            params=params,
            box=box,
            positions=np.concatenate([droplets.positions, nucleation.positions[late]]),
            thresholds=np.concatenate([droplets.thresholds, nucleation.thresholds[late]]),
            nucleation_times=np.concatenate([np.full(N0, np.nan), nucleation.times[late]]),
            protocol=protocol,
            initial_count=N0,
            nucleation_volume=float(sphere_volume(nucleation.radius)),
            seed=droplets.seed,
            nucleation=nucleation,
        )

    @property
    def size(self) -> int:
        """N: capacity of the droplet arrays (initial plus nucleating droplets)."""
        return len(self.thresholds)

    def initial_state(self, c_initial: float | None, initial_radii) -> DropletState:
        """Uniform field c_initial (default c0) and R_i(0) (default ell), padding at V = 0."""
        p, N0 = self.params, self.initial_count
        c_init = p.c0 if c_initial is None else float(c_initial)
        V = np.zeros(self.size)  # padding (V = 0) until a nucleated droplet appears
        if initial_radii is None:
            V[:N0] = float(sphere_volume(p.ell))
        else:
            V[:N0] = sphere_volume(np.broadcast_to(np.asarray(initial_radii, float), (N0,)))
        return DropletState(
            t=0.0,
            field=np.full(self.box.shape, c_init),
            volumes=V,
            cavitation_times=np.full(self.size, np.nan),
        )


@dataclass(frozen=True, eq=False)
class DropletState:
    """Time, field and droplet volumes (see the module docstring for the schema)."""

    t: float
    field: np.ndarray
    volumes: np.ndarray
    cavitation_times: np.ndarray

    def material(self, problem: DropletProblem) -> float:
        """Total material (field plus droplets), conserved by every stepper."""
        return compute_material(self.field, self.volumes, problem.box, problem.params.c_in)

    def is_finite(self) -> bool:
        """All volumes and a sample of the field are finite (cheap check after every step)."""
        f = self.field
        return bool(
            np.isfinite(self.volumes).all() and np.isfinite(f.flat[:: max(1, f.size // 97)]).all()
        )
