"""Time loop of the cell model: adaptive steps, the cavitation event, stopping, Ctrl-C.

Steps are BDF2 (second order, A-stable, damping) once two accepted states exist, backward Euler for
the first step after a start or after the mesh breaks. The local error is estimated from the
deviation of the new state from the polynomial extrapolation of the previous accepted states (see
:func:`_error_estimate`), relative to c in every cell and to R. A step is accepted when the estimate
is at most ``rtol``; the next dt is 0.9 (rtol/err)^(1/order) times the last one, clipped to [0.2,
1.8]. Steps land exactly on the protocol's breakpoints and on every time an observer asks for.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from .state import CellState
from .stepper import CellStepper

__all__ = ["LoopOutcome", "LoopSettings", "run_time_loop"]

_MAX_GROWTH = 1.8  # step ratio; variable-step BDF2 is zero-stable below 1 + sqrt(2)


@dataclass(frozen=True, kw_only=True)
class LoopSettings:
    """Controls of the time loop.

    Attributes:
        rtol: accepted local error per step, relative to c and R.
        dt_initial: first step (s).
        dt_max: largest step (s).
        dt_event: the cavitation time is located to within this (s).
        dt_after_cavitation: first step after the mesh breaks (s).
    """

    rtol: float
    dt_initial: float
    dt_max: float
    dt_event: float
    dt_after_cavitation: float


@dataclass(frozen=True)
class LoopOutcome:
    """Final state and diagnostics of :func:`run_time_loop`."""

    state: CellState
    stop_reason: str
    steps: int
    rejected: int
    dt_min: float
    dt_max: float
    wall_time: float

    @property
    def finished(self) -> bool:
        """True when the loop reached t_end; otherwise ``state`` is the last accepted state of an
        unfinished run ("interrupted" or "step size underflow") and no final answer."""
        return self.stop_reason == "t_end reached"


def run_time_loop(
    stepper: CellStepper,
    state: CellState,
    t_end: float,
    settings: LoopSettings,
    observers: tuple = (),
    stop_times: np.ndarray | None = None,
) -> LoopOutcome:
    """Advance ``state`` to ``t_end``, calling every observer after every accepted step.

    Observers are objects with ``observe(state, stepper)``; ``times()`` (optional) lists times the
    loop must land on. On ``KeyboardInterrupt`` the loop stops and returns the last accepted state
    with stop reason ``"interrupted"`` (after the observers' ``finish``); when the step size
    underflows, with ``"step size underflow"``. Callers must check :attr:`LoopOutcome.finished`:
    :func:`~elastocav.reduced.simulate_cell` raises :class:`~elastocav.errors.RunInterrupted` or
    :class:`~elastocav.errors.RunIncomplete` for an unfinished run.
    """
    start = time.perf_counter()
    targets = [np.asarray(stop_times if stop_times is not None else [], dtype=float)]
    targets.append(stepper.protocol.breakpoints[0])
    for obs in observers:
        if hasattr(obs, "times"):
            targets.append(np.asarray(obs.times(), dtype=float))
    targets = np.unique(np.concatenate([*targets, [t_end]]))
    targets = targets[(targets > state.t) & (targets <= t_end)]
    for obs in observers:
        obs.observe(state, stepper)

    dt = settings.dt_initial
    history: list[CellState] = [state]  # accepted states since the last restart, newest last
    steps = rejected = 0
    dt_lo, dt_hi = math.inf, 0.0
    stop_reason = "t_end reached"
    k = 0
    try:
        while state.t < t_end:
            while k < len(targets) and targets[k] <= state.t * (1 + 1e-14):
                k += 1
            t_next = targets[k] if k < len(targets) else t_end
            dt = min(dt, settings.dt_max)
            landing = state.t + dt >= t_next * (1 - 1e-12)
            step_dt = t_next - state.t if landing else dt
            previous = None
            if len(history) >= 2:
                previous = (history[-2], history[-1].t - history[-2].t)
            outcome = stepper.step(state, step_dt, previous)
            if outcome.cavitates:
                if step_dt > settings.dt_event:
                    rejected += 1
                    dt = max(step_dt / 4.0, settings.dt_event)
                    continue
                # the radius reaches R_cav within [t, t + dt_event]: the mesh breaks at t
                state = replace(state, cavitated=True, t_cav=state.t)
                history = [state]
                dt = settings.dt_after_cavitation
                continue
            if outcome.state is None:
                rejected += 1
                dt = step_dt / 4.0
                if dt < 1e-12 * max(t_end, 1.0):
                    stop_reason = "step size underflow"
                    break
                continue
            new = outcome.state
            factor = _MAX_GROWTH
            if len(history) >= 2:
                err, order = _error_estimate(history[-3:], new)
                if err > settings.rtol:
                    rejected += 1
                    dt = step_dt * max(0.2, 0.9 * (settings.rtol / err) ** (1.0 / order))
                    continue
                factor = 0.9 * (settings.rtol / max(err, 1e-300)) ** (1.0 / order)
                factor = min(_MAX_GROWTH, max(0.2, factor))
            history = [*history[-2:], new]
            state = new
            steps += 1
            dt_lo, dt_hi = min(dt_lo, step_dt), max(dt_hi, step_dt)
            dt = max(dt, step_dt * factor) if landing else step_dt * factor
            for obs in observers:
                obs.observe(state, stepper)
    except KeyboardInterrupt:
        stop_reason = "interrupted"
    for obs in observers:
        if hasattr(obs, "finish"):
            obs.finish()
    return LoopOutcome(
        state, stop_reason, steps, rejected, dt_lo, dt_hi, time.perf_counter() - start
    )


def _error_estimate(history: list[CellState], new: CellState) -> tuple[float, int]:
    """Local error of the step to ``new`` and the exponent of its dependence on dt.

    With three previous states the step was BDF2 and is compared with the quadratic extrapolation
    through them; BDF2's local error (2/9) h^3 u^(3) is about 1/4 of that difference (constant
    steps). With two, the linear extrapolation gives a second difference, half of which is the local
    error dt^2 u''/2 of a first-order step (an overestimate for BDF2, used only right after a
    start).
    """
    ts = np.array([s.t for s in history])
    weights = _extrapolation_weights(ts, new.t)
    c_pred = sum(w * s.c for w, s in zip(weights, history, strict=True))
    R_pred = sum(w * s.R for w, s in zip(weights, history, strict=True))
    err_c = float(np.max(np.abs(new.c - c_pred) / np.abs(new.c)))
    err_R = abs(new.R - R_pred) / new.R
    if len(history) >= 3:
        return 0.25 * max(err_c, err_R), 3
    return 0.5 * max(err_c, err_R), 2


def _extrapolation_weights(ts: np.ndarray, t: float) -> np.ndarray:
    """Lagrange weights of the polynomial through the points ``ts`` evaluated at ``t``."""
    w = np.ones(ts.size)
    for j in range(ts.size):
        for m in range(ts.size):
            if m != j:
                w[j] *= (t - ts[m]) / (ts[j] - ts[m])
    return w
