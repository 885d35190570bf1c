"""The 3D run's cost estimates (validation.budget) bracket what a run really uses."""

import tracemalloc

import pytest

from elastocav import get_preset
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.budget import estimate_memory, minimum_steps


def test_memory_estimate_is_an_upper_estimate_within_a_factor_two():
    params = get_preset("fig2_breakage")
    box = Box(length=60.0, spacing=1.5)  # 64000 cells: the field dominates
    droplets = sample_droplets(params, box.length, rng=3)
    # warm up: the first run of a process loads numba's compiled kernels (~18 MB of Python
    # objects seen by tracemalloc, once per process, not per run; see validation/budget.py)
    warm = Box(length=36.0, spacing=3.0)
    simulate_droplets(params, warm, sample_droplets(params, warm.length, rng=3), t_end=1.0)
    peaks = {}
    for integrator in ("fast", "etd2"):
        tracemalloc.start()
        config = SolverConfig(integrator=integrator)
        simulate_droplets(params, box, droplets, t_end=100.0, config=config)
        peaks[integrator] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    estimate = estimate_memory(params, box.length, box.spacing, t_end=100.0)
    # upper estimate (what the refusal needs) that is not absurdly high: the constants round the
    # fast integrator's measured peaks (61-77 doubles per cell) up to 80, so the ratio is about
    # 1.0-1.4; etd2 (the default) needs less (measured 35 doubles per cell: 6 cached step sizes
    # of 3 factors and the stage arrays), so the estimate bounds it too
    assert peaks["fast"] <= estimate <= 2 * peaks["fast"]
    assert peaks["etd2"] <= estimate


def test_memory_of_the_issue_12_cases_is_far_beyond_a_machine():
    params = get_preset("fig2_breakage")
    assert estimate_memory(params, 1e6, 4.0, t_end=853.0) > 1e15  # --box 1e6
    assert estimate_memory(params, 100.0, 1e-3, t_end=853.0) > 1e15  # --grid-spacing 1e-3
    big = estimate_memory(params, 100.0, 4.0, t_end=853.0, nucleation_rate=1e12)
    assert big > 1e18  # --nucleation-rate 1e12: 8.5e14 droplets


def test_minimum_steps():
    params = get_preset("fig2_breakage")
    assert minimum_steps(params, 4.0, t_end=853.0) == 427  # ceil(853 / dt_max = 2 s)
    # explicit Euler: h^2/(6 D) = 16/300 s
    assert minimum_steps(params, 4.0, t_end=853.0, explicit=True) == pytest.approx(
        853 / (16 / 300), abs=1
    )
    assert minimum_steps(params, 4.0, t_end=1e12) == 5e11
