"""etd2's step control at long steps (docs/validation_solver.md, "Long steps"): the rejection
floor, and the long-step rule (``SolverConfig.long_step_time``) against the plain tolerance.

The stiff scene (``stiff_run``): three intact droplets on the Breakage ramp (thresholds 2-3 MPa,
none cavitates) under the Fig. 3 quench for 400 s from R = 0.3 um, 32 um box, h = 4 um -- the
scene of tests/validation/test_convergence.py's order tests, here with the error control on.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import (
    Box,
    Droplets,
    SolverConfig,
    sample_droplets,
    simulate_droplets,
    steppers,
)
from elastocav.validation.steppers import ExponentialRosenbrockStepper

PARAMS = get_preset("fig3_breakage")


def stiff_run(config, t_end=400.0):
    droplets = Droplets(
        positions=[[10.0, 12.0, 14.0], [22.0, 20.0, 18.0], [6.0, 25.0, 26.0]],
        thresholds=[3e6, 2e6, 2.5e6],
    )
    return simulate_droplets(
        PARAMS,
        Box(length=32.0, spacing=4.0),
        droplets,
        t_end=t_end,
        save_times=[t_end],
        initial_radii=0.3,
        config=config,
    )


def unchecked_steps(monkeypatch, config) -> tuple[int, int]:
    """(accepted steps whose error exceeds their bound, all steps) of the whole Fig. 3 quench in
    the 60 um box of tests/validation/test_convergence.py (sites of seed 8, two droplets
    cavitate), h = 5 um."""
    seen = []
    advance = ExponentialRosenbrockStepper.advance

    def recording(self, state, dt):
        out = advance(self, state, dt)
        seen.append(self.error_last > self._threshold(out[2]))
        return out

    monkeypatch.setattr(ExponentialRosenbrockStepper, "advance", recording)
    box = Box(length=60.0, spacing=5.0)
    t_end = PARAMS.t_final
    droplets = sample_droplets(PARAMS, 60.0, rng=8)
    simulate_droplets(PARAMS, box, droplets, t_end=t_end, save_times=[t_end], config=config)
    monkeypatch.undo()
    return sum(seen), len(seen)


def test_no_step_is_accepted_unchecked_at_unbounded_dt_max(monkeypatch):
    """With dt_max = 1e9 the old floor 1e-9 dt_max accepted every step <= 1 s whatever its error
    (the ends of rejection cascades at the cavitations). Measured at tol 1e-3: 0 of 186 steps
    above their bound now, 6 of 175 with the old floor (run here too, so that the scene is shown
    to reach the floor)."""
    config = SolverConfig(dt_max=1e9, error_tolerance=1e-3)
    bad, total = unchecked_steps(monkeypatch, config)
    assert bad == 0, (bad, total)
    monkeypatch.setattr(steppers, "_DT_FLOOR_S", math.inf)  # the old floor: 1e-9 dt_max = 1 s
    bad_old, total_old = unchecked_steps(monkeypatch, config)
    assert bad_old > 0, (bad_old, total_old)


def test_threshold_and_step_factor_are_continuous_at_tau():
    """The bound tol (tau/dt)^2 beyond tau and the step factor that meets it (est ~ dt^2) join
    the plain rule at dt = tau; without tau both are the plain rule. Exact arithmetic up to
    rounding: 1e-12 relative."""
    S = ExponentialRosenbrockStepper
    long = SimpleNamespace(config=SolverConfig(dt_max=1024.0, long_step_time=1.0))
    plain = SimpleNamespace(config=SolverConfig(dt_max=1024.0))
    tol = long.config.error_tolerance
    assert S._threshold(long, 0.5) == S._threshold(long, 1.0) == tol
    assert S._threshold(long, 4.0) == pytest.approx(tol / 16.0, rel=1e-12)
    assert S._threshold(plain, 4.0) == tol
    for err, dt in [(1e-3, 0.5), (1e-4, 3.0), (1e-2, 8.0), (1e-6, 100.0)]:
        rho = S._step_factor(long, err, dt)
        # the proposed step meets the bound with equality where the estimate scales as dt^2
        assert err * rho**2 == pytest.approx(S._threshold(long, rho * dt), rel=1e-12)
        assert S._step_factor(plain, err, dt) == pytest.approx(math.sqrt(tol / err), rel=1e-12)


def test_checkpoint_and_resume_with_the_long_step_rule_give_the_uninterrupted_answer(tmp_path):
    """The rule adds no step-control memory of its own (it reads error_last and dt_prev, which
    checkpoints keep): a resumed run repeats the uninterrupted one bit for bit."""
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    box = Box(length=60.0, spacing=6.0)
    config = SolverConfig(dt_max=1024.0, long_step_time=1.0)
    kwargs = dict(t_end=400.0, save_times=np.linspace(0, 400.0, 11), config=config)
    full = simulate_droplets(PARAMS, box, droplets, **kwargs)
    ckpt = tmp_path / "ckpt.h5"
    half = full.diagnostics["steps"] // 2
    part = simulate_droplets(
        PARAMS, box, droplets, checkpoint=ckpt, checkpoint_every=20, max_steps=half, **kwargs
    )
    assert part.diagnostics["stop_reason"] == "max_steps"
    resumed = simulate_droplets(PARAMS, box, droplets, checkpoint=ckpt, resume=True, **kwargs)
    assert resumed.diagnostics["steps"] == full.diagnostics["steps"]
    np.testing.assert_array_equal(resumed.radii, full.radii)
    assert resumed.diagnostics["conservation_error"] < 1e-10  # the bound


def test_the_long_step_rule_keeps_long_steps_accurate_on_stiff_droplets():
    """The stiff scene at dt_max = 1024 s, tol 1e-2, against fixed steps of 0.3125 s (~1e-7 um
    from dt = 0.078 s: the background drift's order ~2.5 of test_convergence.py). Measured: plain
    rule 57 steps, 7.5e-4 um; long-step rule (tau 1 s) 123 steps, 5.5e-5 um; at tol 1e-3 288
    steps, 2.8e-5 um (the default, dt_max 2 s: 235 steps, 4.0e-6). Bounds: the rule at least 5x
    more accurate than the plain rule (13.5x measured; a rule that did nothing fails), and
    tightening the tolerance 10x buys at least a factor 1.25 (2x measured)."""
    ref = stiff_run(SolverConfig(error_tolerance=10.0, dt_max=0.3125, dt_initial=0.3125))
    assert np.all((ref.final_radii > 0.4) & (ref.final_radii < 0.7))  # intact, on the ramp

    def error(**kw):
        res = stiff_run(SolverConfig(dt_max=1024.0, **kw))
        return np.abs(res.final_radii - ref.final_radii).max()

    plain, rule = error(), error(long_step_time=1.0)
    tight = error(long_step_time=1.0, error_tolerance=1e-3)
    assert rule < plain / 5.0, (rule, plain)
    assert tight < rule / 1.25, (tight, rule)
