r"""Time steppers with one API: ``explicit`` (the paper's method, reference) and ``fast`` (default).

Both advance the semi-discrete system (7-point Laplacian on the grid, droplets through the coupling
of :mod:`elastocav.validation.coupling`)

.. math:: \partial_t c = D\nabla_h^2 c - \sum_i q_i\,w_i/h^3,\qquad c_\mathrm{in}\,\dot V_i = q_i,

which conserves the total material :math:`\sum_j c_j h^3 + c_\mathrm{in}\sum_i V_i` exactly: the
droplets gain what the kernels remove, and both boundary conditions conserve the field sum.

* ``explicit``: forward Euler for field and droplets, dt <= safety * h^2/(6D) and
  dt <= safety / (droplet exchange rate).
* ``fast``: Lie splitting. (1) Exchange: fluxes from the current field with the droplet's own
  equilibrium concentration linearly implicit (stable for any dt on the stiff Breakage ramp),
  removed from the kernel cells at once; (2) diffusion: the exact propagator
  (cosine transform for no-flux walls, Fourier for periodic) over dt -- no stability limit tied to
  h. dt adapts so that no radius changes by more than ``growth_tolerance`` per step, capped at
  ``dt_max``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from elastocav.parameters import Parameters
from elastocav.validation.coupling import Coupling, DropletCoupling
from elastocav.validation.dynamics import (
    compute_equilibrium,
    radii_from_volumes,
    volumes_from_radii,
)
from elastocav.validation.grid import Box, laplacian, make_propagator

__all__ = ["Integrator", "SolverConfig", "Stepper"]


class Integrator(enum.Enum):
    """Time integration scheme."""

    EXPLICIT = "explicit"  #: forward Euler (the paper's method)
    FAST = "fast"  #: exact diffusion propagator + implicit exchange, adaptive dt


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Numerical settings of the 3D solver (physical settings are in Parameters and Box)."""

    integrator: Integrator = Integrator.FAST
    """Time stepper."""
    coupling: Coupling = Coupling.SPHERE
    """Droplet-grid coupling."""
    dt_max: float = 2.0
    """Largest step of the fast integrator, in s."""
    dt_initial: float = 0.01
    """First step of the fast integrator, in s (then at most doubled per step)."""
    growth_tolerance: float = 0.01
    """Fast integrator: largest relative radius change of any droplet in one step."""
    explicit_safety: float = 0.9
    """Explicit integrator: fraction of the forward-Euler stability limits used as dt."""
    kernel_width_cells: float = 1.0
    """s_h: smallest coupling-kernel width, in grid cells (sphere coupling)."""
    kernel_width_radii: float = 1.5
    """s_R: coupling-kernel width in droplet radii once that is wider (sphere coupling)."""
    kernel_cutoff: float = 2.0
    """Kernel cut at this many widths."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "integrator", Integrator(self.integrator))
        object.__setattr__(self, "coupling", Coupling(self.coupling))
        for name in (
            "dt_max",
            "dt_initial",
            "growth_tolerance",
            "kernel_width_cells",
            "kernel_width_radii",
            "kernel_cutoff",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"parameter {name}={v!r} outside the allowed range: finite > 0")
        if not (0 < self.explicit_safety <= 1):
            raise ValueError(f"parameter explicit_safety={self.explicit_safety!r}: need (0, 1]")
        if self.kernel_width_radii < 1.2:
            raise ValueError(
                f"parameter kernel_width_radii={self.kernel_width_radii!r}: need >= 1.2 so that "
                "the self-potential correction 4 pi g R/h stays below 1"
            )


class Stepper:
    """One integrator bound to parameters, box, droplets and a cooling protocol.

    ``step(field, volumes, t, dt) -> (field, volumes, q)`` advances by dt (q: fluxes used);
    ``next_dt(field, volumes, t, q_last, dt_last) -> dt`` proposes the next step.

    Fixed capacity: a droplet with V = 0 is padding (not nucleated yet). It exchanges nothing
    (q = 0) and stays at V = 0; active droplets never reach 0 (V >= V_min).
    """

    def __init__(
        self, params: Parameters, box: Box, positions, thresholds, protocol, config: SolverConfig
    ):
        self.params, self.box, self.config, self.protocol = params, box, config, protocol
        self.thresholds = np.asarray(thresholds, dtype=float)
        self.coupling = DropletCoupling(
            np.asarray(positions, dtype=float).reshape(-1, 3),
            box,
            config.coupling,
            width_cells=config.kernel_width_cells,
            width_radii=config.kernel_width_radii,
            cutoff=config.kernel_cutoff,
        )
        self.h3 = box.cell_volume
        self.V_min = float(volumes_from_radii(1e-3 * params.ell))
        self.V_pad = float(volumes_from_radii(params.ell))  # stand-in volume of padding droplets
        self.explicit = config.integrator is Integrator.EXPLICIT
        if not self.explicit:
            self.propagate = make_propagator(box, params.D)

    # ------------------------------------------------------------------ fluxes
    def _fluxes(self, field, V, t_eq, dt, scheme, theta, dt_hist=None):
        p = self.params
        pad = V <= 0.0
        has_pad = bool(pad.any())
        if has_pad:
            V = np.where(pad, self.V_pad, V)
        R = radii_from_volumes(V)
        groups = self.coupling.groups(R)
        c_read = self.coupling.read(field, groups)
        c_eq, dc_dV = compute_equilibrium(R, self.thresholds, float(self.protocol.c_sat(t_eq)), p)
        tau = p.D * (dt if dt_hist is None else dt_hist) / self.box.spacing**2
        q = self.coupling.fluxes(
            groups,
            R,
            c_read,
            c_eq,
            dc_dV,
            tau=tau,
            scheme=scheme,
            D=p.D,
            c_in=p.c_in,
            dt=dt,
            theta=theta,
            active=~pad if has_pad else None,
        )
        # a droplet cannot give away more than it holds (keeps V > 0; conservation unaffected)
        q = np.maximum(q, -p.c_in * (V - self.V_min) / dt)
        if has_pad:
            q[pad] = 0.0
        return q, groups, R, dc_dV

    def step(
        self, field: np.ndarray, V: np.ndarray, t: float, dt: float, dt_history: float | None = None
    ):
        """Advance (field, V) from t to t + dt.

        ``dt_history``: step size of the preceding steps, for the self-field history sum of the
        fast integrator (default dt; the loop passes the regular step when it shortens one to land
        on an output time).
        """
        p = self.params
        dt_hist = dt if dt_history is None else dt_history
        if self.explicit:
            if len(V):
                q, groups, _, _ = self._fluxes(field, V, t, dt, "euler", 0.0)
                removed = self.coupling.scatter(q * dt, groups) / self.h3
                V = V + q * dt / p.c_in
            else:
                q, removed = np.zeros(0), 0.0
            field = field + (p.D * dt) * laplacian(field, self.box) - removed
            return field, V, q
        if len(V):
            q, groups, _, _ = self._fluxes(field, V, t + dt, dt, "exact", 1.0, dt_hist)
            field = field - self.coupling.scatter(q * dt, groups) / self.h3
            V = V + q * dt / p.c_in
        else:
            q = np.zeros(0)
        return self.propagate(field, dt), V, q

    # ------------------------------------------------------------------ step size
    def next_dt(self, field, V, t: float, q_last, dt_last: float | None) -> float:
        """Proposed next step (before clipping to output times)."""
        p, h = self.params, self.box.spacing
        if self.explicit:
            dt = self.config.explicit_safety * h**2 / (6.0 * p.D)
            active = V > 0.0
            if active.any():
                R = radii_from_volumes(np.where(active, V, self.V_pad))
                groups = self.coupling.groups(R)
                _, dc_dV = compute_equilibrium(R, self.thresholds, float(self.protocol.c_sat(t)), p)
                g = self.coupling.self_potential(groups, 0.0, "euler")
                S = np.empty(len(V))
                for gr in groups:
                    S[gr.idx] = gr.a[0][:, 0] * gr.a[1][:, 0] * gr.a[2][:, 0]
                conductance = 4.0 * math.pi * p.D * R / (1.0 - 4.0 * math.pi * g * R / h)
                rate = conductance * (S / self.h3 + dc_dV / p.c_in)
                dt = min(dt, self.config.explicit_safety / float(rate[active].max()))
            return dt
        if dt_last is None:
            return min(self.config.dt_initial, self.config.dt_max)
        dt = min(self.config.dt_max, 2.0 * dt_last)
        if len(V) and q_last is not None and len(q_last):
            # |dR/dt| / R of the active droplets (padding: q = V = 0)
            rel = np.divide(np.abs(q_last), 3.0 * p.c_in * V, out=np.zeros(len(V)), where=V > 0.0)
            fastest = float(rel.max())
            if fastest > 0:
                dt = min(dt, self.config.growth_tolerance / fastest)
        return dt

    def remove_material(self, field: np.ndarray, amounts: np.ndarray) -> np.ndarray:
        """``field`` less ``amounts[i]`` (material) taken through droplet i's narrowest kernel."""
        groups = self.coupling.groups(np.zeros(len(amounts)))
        return field - self.coupling.scatter(amounts, groups) / self.h3
