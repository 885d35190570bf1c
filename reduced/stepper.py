r"""One implicit time step of the cell: the field (BDF2 or backward Euler) coupled to the droplet.

After cavitation (or before it, without the held option) the radius at the end of the step,
R', is the root of its material balance,

.. math::
    g(R') = c_\mathrm{in}\tfrac{4\pi}{3}R'^3 - M'(R') = 0,
    \qquad a_0 M' + a_1 M^n + a_2 M^{n-1} = \mathrm{loss}(R'),

where ``loss`` is what leaves the field in a step whose inner boundary value
:math:`c_\mathrm{eq}(P(R'), c_\mathrm{sat}(t'))` and (moving mode) grid depend on R'. In the
quasi-static limit this is Eq. [radial_dynamics], :math:`\dot R = D(c - c_\mathrm{eq})/(R
c_\mathrm{in})`, with c the concentration seen across the depleted shell. Before cavitation, with
the held option, R' instead solves :math:`c_\mathrm{eq}(P_\mathrm{BR}(R')) = c_1'` (the mesh holds
the droplet in equilibrium with the adjacent cell), which gives the droplet exactly the material its
volume needs. The roots are found by secant iterations to round-off; the droplet receives exactly
what the field gives, so the total material closes to round-off whatever the iteration count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from elastocav.geometry import FOUR_PI_OVER_3
from elastocav.kinetics import equilibrium_concentration
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol

from .dynamics import (
    boundary_concentration,
    compute_bdf_coefficients,
    compute_held_material,
    make_held_material,
    solve_field_step,
)
from .grid import compute_shell_volumes
from .state import CellGeometry, CellState, InnerBoundary

__all__ = ["CellStepper", "StepOutcome"]


@dataclass(frozen=True)
class StepOutcome:
    """Result of :meth:`CellStepper.step`.

    Attributes:
        state: the new state (``None`` when the step was refused).
        cavitates: the droplet's radius would pass R_cav during this step (the loop shortens the
        step
            or switches the droplet to the broken-mesh law).
        iterations: secant iterations used for the droplet radius.
    """

    state: CellState | None
    cavitates: bool
    iterations: int


class CellStepper:
    """Implicit (BDF2 / backward-Euler) stepper of one cell (see the module docstring).

    Args:
        params: physical parameters.
        protocol: cooling protocol giving c_sat(t).
        geometry: cell radius, resolution and inner-boundary mode.
        P_cav: cavitation threshold of the central droplet (Pa).
        held: before cavitation, hold the droplet at the radius where the mesh balances the first
            cell's concentration (quasi-static); otherwise it follows Eq. [radial_dynamics] with the
            Breakage ramp and lags behind that radius by its relaxation time.
        uptake: the sub-cavitation droplets take up material (see
            :func:`~elastocav.reduced.dynamics.compute_held_material`).
    """

    def __init__(
        self,
        params: Parameters,
        protocol: CoolingProtocol,
        geometry: CellGeometry,
        P_cav: float,
        held: bool = True,
        uptake: bool = False,
    ) -> None:
        self.params = params
        self.held = held
        self.uptake = uptake
        self.protocol = protocol
        self.geometry = geometry
        self.P_cav = P_cav

    def initial_state(self) -> CellState:
        """c = c0 everywhere, the droplet at R = ell (in equilibrium with c0 at t = 0)."""
        p = self.params
        c = np.full(self.geometry.n_cells, p.c0)
        return CellState(t=0.0, c=c, R=p.ell, droplet_material=p.c_in * FOUR_PI_OVER_3 * p.ell**3)

    def faces(self, state: CellState) -> np.ndarray:
        """Face radii (um) of the grid carrying ``state.c``."""
        return self.geometry.faces(state.R)

    def contents(self, state: CellState) -> np.ndarray:
        """Material per volume in each cell (1/nu): c, plus what small droplets hold with uptake."""
        if not self.uptake:
            return state.c
        held, _ = compute_held_material(state.c, float(self.protocol.c_sat(state.t)), self.params)
        return state.c + held

    def field_material(self, state: CellState) -> float:
        """Material outside the central droplet, in 1/nu um^3."""
        return float(np.dot(self.contents(state), compute_shell_volumes(self.faces(state))))

    def step(
        self, state: CellState, dt: float, previous: tuple[CellState, float] | None = None
    ) -> StepOutcome:
        """Advance ``state`` by ``dt`` (s); see :class:`StepOutcome`.

        With ``previous = (state_before, its_dt)`` the step is BDF2 (second order), else backward
        Euler. A step whose iterations fail (no convergence, overflow at a trial radius) is refused
        (``state is None``), and the loop retries with a shorter one.
        """
        try:
            return self._step(state, dt, previous)
        except (FloatingPointError, np.linalg.LinAlgError):
            return StepOutcome(None, False, 0)

    def _step(self, state: CellState, dt: float, previous) -> StepOutcome:
        p, geo = self.params, self.geometry
        t_new = state.t + dt
        c_sat = float(self.protocol.c_sat(t_new))
        faces_n = geo.faces(state.R)
        history: tuple = ((self.contents(state), faces_n),)
        coefficients = compute_bdf_coefficients(dt, None)
        M_m = 0.0
        if previous is not None:
            prev, dt_prev = previous
            history = (*history, (self.contents(prev), geo.faces(prev.R)))
            coefficients = compute_bdf_coefficients(dt, dt_prev)
            M_m = prev.droplet_material
        a0, a1, a2 = coefficients
        M_n = state.droplet_material
        moving = geo.inner is InnerBoundary.MOVING
        vol = FOUR_PI_OVER_3 * p.c_in
        held_material = make_held_material(p, c_sat) if self.uptake else None

        if self.held and not state.cavitated:

            def residual(R):
                faces_new = geo.faces(R) if moving else faces_n
                c, loss = solve_field_step(
                    history,
                    faces_new,
                    0.0,
                    dt,
                    p.D,
                    coefficients,
                    (M_n, M_m),
                    removed_to=vol * R**3,
                    held=held_material,
                    c_guess=state.c,
                )
                c_b = boundary_concentration(R, False, c_sat, p, self.P_cav)
                return c_b - c[0], c, loss

            R0 = state.R
            g0, c, loss = residual(R0)
            # first guess: dc_eq/dR of a ramp from ell to the growth pressure at R_cav (the
            # Breakage law itself)
            P_top = float(p.material.growth_pressure(self.P_cav))
            slope = (
                float(equilibrium_concentration(P_top, c_sat, p.c_in_kT))
                * P_top
                / ((p.R_cav - p.ell) * p.c_in_kT)
            )
            slope += a0 * p.c_in * 4.0 * np.pi * R0**2 / compute_shell_volumes(faces_n)[0]
            R, c, loss, iterations, ok = self._secant(
                residual, R0, g0, c, loss, R0 - g0 / slope, 1e-15 * p.c0
            )
        else:

            def field(R):
                faces_new = geo.faces(R) if moving else faces_n
                c_b = boundary_concentration(R, state.cavitated, c_sat, p, self.P_cav)
                return solve_field_step(
                    history,
                    faces_new,
                    c_b,
                    dt,
                    p.D,
                    coefficients,
                    held=held_material,
                    c_guess=state.c,
                )

            def residual(R):
                c, loss = field(R)
                return vol * R**3 - (loss - a1 * M_n - a2 * M_m) / a0, c, loss

            if state.cavitated and not moving:
                # boundary condition and grid do not depend on R: one linear solve, R from the
                # balance
                c, loss = field(state.R)
                material = (loss - a1 * M_n - a2 * M_m) / a0
                R = (material / vol) ** (1.0 / 3.0)
                new = replace(state, t=t_new, c=c, R=R, droplet_material=material)
                return StepOutcome(new, False, 1)
            tol = 1e-14 * (M_n + self.field_material(state))
            R0 = state.R
            g0, c, loss = residual(R0)
            # first guess: only the droplet volume responds to R
            R, c, loss, iterations, ok = self._secant(
                residual, R0, g0, c, loss, R0 - g0 / (vol * 3.0 * R0**2), tol
            )
        if not ok:
            return StepOutcome(None, False, iterations)
        if not state.cavitated and R > p.R_cav:
            return StepOutcome(None, True, iterations)
        material = (loss - a1 * M_n - a2 * M_m) / a0
        new = replace(state, t=t_new, c=c, R=R, droplet_material=material)
        return StepOutcome(new, False, iterations)

    def _secant(self, residual, R0, g0, c0, loss0, R1, tol):
        """Secant iterations on g(R) = 0 from R0 (g = g0) and R1: (R, c, loss, its, converged)."""
        if abs(g0) <= tol:
            return R0, c0, loss0, 1, True
        R1 = max(R1, 0.5 * R0)
        iteration = 1
        for iteration in range(2, 60):
            g1, c1, loss1 = residual(R1)
            if abs(g1) <= tol or abs(R1 - R0) <= 1e-15 * R1:
                return R1, c1, loss1, iteration, True
            if g1 == g0:
                break
            R2 = R1 - g1 * (R1 - R0) / (g1 - g0)
            if not (math.isfinite(R2) and R2 > 0.0):
                break
            R0, g0 = R1, g1
            R1 = R2
        return R1, None, math.nan, iteration, False
