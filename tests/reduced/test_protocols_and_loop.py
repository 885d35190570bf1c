"""Cell model under multi-rate protocols, the cavitation event, and the time loop's stop reasons."""

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.protocols import CoolingProtocol
from elastocav.reduced import simulate_cell
from elastocav.reduced.loop import LoopSettings, run_time_loop
from elastocav.reduced.state import CellGeometry, InnerBoundary
from elastocav.reduced.stepper import CellStepper


def test_rate_increase_after_cavitation_triggers_a_second_wave_of_crossings():
    # Fig. 5 / SI "Temperature protocol changes": raising the rate after the first cavitation raises
    # the depleted profile (its amplitude scales with alpha), so thresholds are crossed again
    params = get_preset("fig5_double_quench")
    ((t_switch, _),) = params.rate_changes
    res = simulate_cell(params, 5.4e-6, n_cells=24, rtol=1e-3)
    first = res.N[res.times <= t_switch].max()
    at_switch = res.N[np.searchsorted(res.times, t_switch)]
    second = res.N[res.times > t_switch].max()
    # measured: 0.71 in the slow segment, 0.20 at the switch, 0.98 after it
    assert second > first > at_switch
    assert res.t_cav < t_switch


def test_held_droplet_cavitates_after_the_uniform_estimate_and_before_the_lagging_one():
    from elastocav.theory import density as theory

    params = get_preset("fig2_breakage")
    held = simulate_cell(params, 1e-5, n_cells=24, rtol=1e-3)
    lagging = simulate_cell(params, 1e-5, n_cells=24, rtol=1e-3, held_before_cavitation=False)
    # With c = c0 at the droplet it would cavitate at t_first (c_eq(P_cav_min) = c0). Feeding its
    # growth from ell to R_cav depletes its surroundings, so it cavitates later (measured 75.2 s vs
    # 62.7 s); following Eq. [radial_dynamics] instead of sitting at the held radius adds a lag
    # (measured 75.6 s). The event is located to within dt_event = 1e-5 t_final.
    t_first = theory.first_cavitation_time(params)
    assert t_first < held.t_cav < lagging.t_cav
    # after cavitation both droplets grow alike: same radius at the end within 1%
    assert held.R[-1] == pytest.approx(lagging.R[-1], rel=1e-2)


class _InterruptAt:
    def __init__(self, t):
        self.t = t

    def observe(self, state, stepper):
        if state.t > self.t:
            raise KeyboardInterrupt


def test_ctrl_c_keeps_the_last_state_and_says_so():
    params = get_preset("fig2_breakage")
    protocol = CoolingProtocol.from_parameters(params)
    geometry = CellGeometry(L=20.0, n_cells=12, inner=InnerBoundary.MOVING, R_cav=params.R_cav)
    stepper = CellStepper(params, protocol, geometry, params.P_cav_min)
    settings = LoopSettings(
        rtol=1e-3, dt_initial=1e-3, dt_max=10.0, dt_event=1e-2, dt_after_cavitation=1e-5
    )
    out = run_time_loop(
        stepper, stepper.initial_state(), protocol.t_final, settings, (_InterruptAt(100.0),)
    )
    assert out.stop_reason == "interrupted"
    assert 100.0 < out.state.t < protocol.t_final
    assert out.state.cavitated
