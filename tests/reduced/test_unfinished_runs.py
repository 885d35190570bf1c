"""An interrupted or unfinished cell run is never presented as a result (issue 12).

Before: run_time_loop swallowed Ctrl-C and nobody checked its stop reason, so an interrupt during
``solve_density_dynamic`` gave a brentq sign error or a slightly different n (7.6305e-6 instead of
7.630454e-6), and ``rtol=1e-12`` stopped at t = 75 of 853 s ("step size underflow") and still
returned R_final.
"""

import pytest

from elastocav import get_preset
from elastocav.errors import RunIncomplete, RunInterrupted
from elastocav.reduced import simulate_cell, solve_density_dynamic
from elastocav.reduced.stepper import CellStepper, StepOutcome


def _interrupt_after(monkeypatch, calls: int):
    """Make the stepper raise KeyboardInterrupt (what SIGINT does) after ``calls`` steps in total."""
    original = CellStepper.step
    count = {"n": 0}

    def step(self, *args, **kwargs):
        count["n"] += 1
        if count["n"] > calls:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(CellStepper, "step", step)


def test_interrupted_cell_run_raises_with_the_partial_run(monkeypatch):
    params = get_preset("fig2_breakage")
    _interrupt_after(monkeypatch, 40)
    with pytest.raises(RunInterrupted, match=r"interrupted at t = .* of 853") as info:
        simulate_cell(params, 1e-5, n_cells=12, rtol=1e-2)
    partial = info.value.partial
    assert isinstance(info.value, KeyboardInterrupt)  # Ctrl-C semantics: not caught as Exception
    assert partial.stop_reason == "interrupted"
    assert 0 < info.value.t == partial.times[-1] < params.t_final
    assert partial.balance_error < 1e-10  # what was computed until then is sound and kept


def test_interrupted_density_search_returns_no_density(monkeypatch):
    params = get_preset("fig2_breakage")
    # one cell run is ~100 steps at this resolution: interrupt inside the third run
    _interrupt_after(monkeypatch, 250)
    with pytest.raises(RunInterrupted, match="density search interrupted"):
        solve_density_dynamic(params, n_cells=12, rtol=1e-2)


def test_step_size_underflow_raises_instead_of_returning(monkeypatch):
    """Failed steps until dt underflows (what rtol = 1e-12 does after the mesh breaks, 34 s of CPU;
    emulated here by a stepper that fails every step after t = 50 s)."""
    params = get_preset("fig2_breakage")
    original = CellStepper.step

    def step(self, state, dt, previous):
        if state.t > 50.0:
            return StepOutcome(None, False, 0)
        return original(self, state, dt, previous)

    monkeypatch.setattr(CellStepper, "step", step)
    with pytest.raises(RunIncomplete, match="step size underflow; parameter rtol") as info:
        simulate_cell(params, 1e-5, n_cells=12, rtol=1e-2)
    assert 50.0 < info.value.t < params.t_final
    assert info.value.partial.stop_reason == "step size underflow"
    with pytest.raises(RunIncomplete, match="no density was found"):
        solve_density_dynamic(params, n_cells=12, rtol=1e-2)
