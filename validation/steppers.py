r"""Time steppers of the 3D solver, one class per scheme, all with the same small API.

Each advances the semi-discrete system of :mod:`~elastocav.validation.exchange` (7-point
Laplacian, droplets through the coupling), which conserves the total material
:math:`\sum_j c_j h^3 + c_\mathrm{in}\sum_i V_i` exactly: the droplets gain what the kernels
remove, and both boundary conditions conserve the field sum.

* :class:`ExplicitEulerStepper` (``explicit``, the paper's method): forward Euler for field and
  droplets, dt <= safety * h^2/(6D) and dt <= safety / (droplet exchange rate).
* :class:`LieSplittingStepper` (``fast``): Lie splitting. (1) Exchange: fluxes from the current
  field with the droplet's own equilibrium concentration linearly implicit (stable for any dt on
  the stiff Breakage ramp), removed from the kernel cells at once; (2) diffusion: the exact
  propagator (cosine transform for no-flux walls, Fourier for periodic) over dt -- no stability
  limit tied to h. dt adapts so that no radius changes by more than ``growth_tolerance`` per
  step, capped at ``dt_max``; it snaps to the ladder dt_max 2^(-k/8) so that the caches of
  propagators and self-sums hit.

The API the loop (:mod:`~elastocav.validation.loop`) uses, and nothing else:

* ``propose_dt(state) -> dt``: the next step before the loop shortens it to land on a time;
* ``advance(state, dt) -> (field, volumes)``: the state dt later; the stepper remembers what its
  step control needs (the last fluxes and steps) only once the step is complete (Ctrl-C safe);
* ``restart()``: forget the step-control history (a droplet appeared);
* ``remove_material(field, amounts)``: the field less ``amounts[i]`` taken through droplet i's
  narrowest kernel (a nucleating droplet's material);
* ``memory()`` / ``restore(memory)``: the step-control history for checkpoints.

Adding a scheme is one subclass here with its :class:`~elastocav.validation.config.Integrator`
member as ``integrator``; :func:`make_stepper` finds it.

Fixed capacity: a droplet with V = 0 is padding (not nucleated yet). It exchanges nothing (q = 0)
and stays at V = 0; active droplets never reach 0 (V >= V_min).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from elastocav.geometry import sphere_radius, sphere_volume
from elastocav.validation.config import Integrator, SolverConfig
from elastocav.validation.coupling import DropletCoupling
from elastocav.validation.dynamics import compute_equilibrium
from elastocav.validation.exchange import compute_exchange, exchange_field
from elastocav.validation.grid import laplacian, make_propagator
from elastocav.validation.state import DropletProblem, DropletState

__all__ = ["ExplicitEulerStepper", "LieSplittingStepper", "Stepper", "make_stepper"]

_REGISTRY: dict[Integrator, type[Stepper]] = {}


class Stepper:
    """Base class: the coupling, the exchange and the step-control memory of every scheme."""

    integrator: ClassVar[Integrator]

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        _REGISTRY[cls.integrator] = cls

    def __init__(self, problem: DropletProblem, config: SolverConfig):
        self.problem, self.config = problem, config
        self.params, self.box, self.protocol = problem.params, problem.box, problem.protocol
        self.thresholds = np.asarray(problem.thresholds, dtype=float)
        self.coupling = DropletCoupling(
            np.asarray(problem.positions, dtype=float).reshape(-1, 3),
            problem.box,
            config.coupling,
            width_cells=config.kernel_width_cells,
            width_radii=config.kernel_width_radii,
            cutoff=config.kernel_cutoff,
        )
        self.V_min = float(sphere_volume(1e-3 * self.params.ell))
        self.V_pad = float(sphere_volume(self.params.ell))  # stand-in volume of padding
        self.q_last: np.ndarray | None = None  # fluxes of the last completed step
        self.dt_last: float | None = None  # proposal that the last completed step came from
        self.dt_prev: float | None = None  # size of the last completed step
        self._proposal: float | None = None

    # ------------------------------------------------------------------ the loop's API
    def propose_dt(self, state: DropletState) -> float:
        """The next step (s) before the loop shortens it to land on an output or event time."""
        self._proposal = self._propose(state)
        return self._proposal

    def advance(self, state: DropletState, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(field, volumes)`` at state.t + dt; the step-control memory is updated at the end."""
        field, volumes, q = self._advance(state, dt)
        self.q_last, self.dt_prev, self.dt_last = q, dt, self._proposal
        return field, volumes

    def restart(self) -> None:
        """Forget the step-control history (a droplet appeared: it has no flux history)."""
        self.dt_last = None

    def remove_material(self, field: np.ndarray, amounts: np.ndarray) -> np.ndarray:
        """``field`` less ``amounts[i]`` (material) taken through droplet i's narrowest kernel."""
        groups = self.coupling.groups(np.zeros(len(amounts)))
        return field - exchange_field(self.coupling, amounts, groups)

    def memory(self) -> dict:
        """Step-control history (for a checkpoint); None where there is none yet."""
        return {"q_last": self.q_last, "dt_last": self.dt_last, "dt_prev": self.dt_prev}

    def restore(self, memory: dict) -> None:
        """Inverse of :meth:`memory`."""
        self.q_last, self.dt_last, self.dt_prev = (
            memory.get("q_last"),
            memory.get("dt_last"),
            memory.get("dt_prev"),
        )

    # ------------------------------------------------------------------ per scheme
    def _propose(self, state: DropletState) -> float:
        raise NotImplementedError

    def _advance(self, state: DropletState, dt: float):
        raise NotImplementedError

    def _exchange(self, field, V, t_eq: float, dt: float, scheme: str, theta: float, dt_hist):
        return compute_exchange(
            self.coupling,
            self.params,
            self.thresholds,
            field,
            V,
            float(self.protocol.c_sat(t_eq)),
            dt=dt,
            scheme=scheme,
            theta=theta,
            tau=self.params.D * dt_hist / self.box.spacing**2,
            V_pad=self.V_pad,
            V_min=self.V_min,
        )


def make_stepper(problem: DropletProblem, config: SolverConfig) -> Stepper:
    """The stepper of ``config.integrator`` bound to ``problem``."""
    return _REGISTRY[config.integrator](problem, config)


class ExplicitEulerStepper(Stepper):
    """Forward Euler for field and droplets (the paper's method); see the module docstring."""

    integrator = Integrator.EXPLICIT

    def _advance(self, state, dt):
        p, field, V = self.params, state.field, state.volumes
        if len(V):
            ex = self._exchange(field, V, state.t, dt, "euler", 0.0, dt)
            q = ex.q
            removed = exchange_field(self.coupling, q * dt, ex.groups)
            V = V + q * dt / p.c_in
        else:
            q, removed = np.zeros(0), 0.0
        field = field + (p.D * dt) * laplacian(field, self.box) - removed
        return field, V, q

    def _propose(self, state):
        p, h, V = self.params, self.box.spacing, state.volumes
        dt = self.config.explicit_safety * h**2 / (6.0 * p.D)
        active = V > 0.0
        if active.any():
            R = sphere_radius(np.where(active, V, self.V_pad))
            groups = self.coupling.groups(R)
            c_sat = float(self.protocol.c_sat(state.t))
            _, dc_dV = compute_equilibrium(R, self.thresholds, c_sat, p)
            g = self.coupling.self_potential(groups, 0.0, "euler")
            S = np.empty(len(V))
            for gr in groups:
                S[gr.idx] = gr.a[0][:, 0] * gr.a[1][:, 0] * gr.a[2][:, 0]
            conductance = 4.0 * math.pi * p.D * R / (1.0 - 4.0 * math.pi * g * R / h)
            rate = conductance * (S / self.box.cell_volume + dc_dV / p.c_in)
            dt = min(dt, self.config.explicit_safety / float(rate[active].max()))
        return dt


_LADDER = 8  # fast dt snaps to dt_max * 2^(-k/8): caches of propagators and self-sums hit


def snap_to_ladder(dt: float, dt_max: float) -> float:
    """The largest dt_max 2^(-k/8) (k >= 0) that is <= dt."""
    k = math.ceil(-_LADDER * math.log2(dt / dt_max) - 1e-9)
    return dt_max * 2.0 ** (-max(k, 0) / _LADDER)


class LieSplittingStepper(Stepper):
    """Implicit exchange, then exact diffusion (first order in dt); see the module docstring."""

    integrator = Integrator.FAST

    def __init__(self, problem: DropletProblem, config: SolverConfig):
        super().__init__(problem, config)
        self.propagate = make_propagator(problem.box, problem.params.D)

    def _advance(self, state, dt):
        p, field, V = self.params, state.field, state.volumes
        # the self-field history sum uses the size of the steps before (the last completed one),
        # not a step the loop shortened to land on a time
        dt_hist = self.dt_prev or dt
        if len(V):
            ex = self._exchange(field, V, state.t + dt, dt, "exact", 1.0, dt_hist)
            q = ex.q
            field = field - exchange_field(self.coupling, q * dt, ex.groups)
            V = V + q * dt / p.c_in
        else:
            q = np.zeros(0)
        return self.propagate(field, dt), V, q

    def _propose(self, state):
        cfg, V, q_last = self.config, state.volumes, self.q_last
        if self.dt_last is None:
            dt = min(cfg.dt_initial, cfg.dt_max)
        else:
            dt = min(cfg.dt_max, 2.0 * self.dt_last)
            if len(V) and q_last is not None and len(q_last):
                # |dR/dt| / R of the active droplets (padding: q = V = 0)
                rel = np.divide(
                    np.abs(q_last), 3.0 * self.params.c_in * V, out=np.zeros(len(V)), where=V > 0.0
                )
                fastest = float(rel.max())
                if fastest > 0:
                    dt = min(dt, cfg.growth_tolerance / fastest)
        return snap_to_ladder(dt, cfg.dt_max)
