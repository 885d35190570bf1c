"""Generations of cavitated droplets under multi-rate protocols (Fig. 5, SI Fig. [Triple_quench])."""

import math

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.protocols import CoolingProtocol
from elastocav.reduced import (
    simulate_cell,
    solve_density_dynamic,
    solve_generations,
)

# 16 cells and rtol 1e-2 are within 1% of the converged density on the paper's presets
# (bench/bench_reduced.py); measured here: generation densities within 7% (the worst: n_2 of Fig. 5) and final radii within
# 0.6% of the default resolution (24 cells, 1e-3), far below the differences the tests look at.
COARSE = {"n_cells": 16, "rtol": 1e-2}
V_CAV = 4.0 * math.pi / 3.0  # R_cav = 1 um in every preset used here


@pytest.fixture(scope="module")
def double_quench():
    return solve_generations(get_preset("fig5_double_quench"), **COARSE)


@pytest.fixture(scope="module")
def triple_quench():
    return solve_generations(get_preset("si_triple_quench"), **COARSE)


def _held_material(result):
    """sum_k n_k c_in (V_k - V_cav) of the final radii."""
    V = 4.0 * math.pi / 3.0 * result.final_radii**3
    return float(np.sum(result.densities * result.params.c_in * (V - V_CAV)))


def test_single_rate_gives_one_generation_equal_to_the_dynamic_density():
    params = get_preset("fig3_breakage")
    result = solve_generations(params, **COARSE)
    assert result.n_generations == 1 and result.segments.tolist() == [0]
    # the same root search over the same deterministic cell runs: equal to round-off of brentq's path
    n = solve_density_dynamic(params, **COARSE)
    assert result.densities[0] == pytest.approx(n, rel=1e-12)
    run = simulate_cell(params, n, **COARSE)
    assert result.onset_times[0] == pytest.approx(run.t_cav, rel=1e-12)
    # one generation: the growth law is the paper's Eq. [Droplet_long_term_growth] at t_final
    protocol = CoolingProtocol.from_parameters(params)
    V_law = V_CAV + (protocol.c_sat(run.t_cav) - params.c_final) / (n * params.c_in)
    assert 4 * math.pi / 3 * result.final_radii[0] ** 3 == pytest.approx(V_law, rel=1e-12)


def test_double_quench_gives_a_second_smaller_generation_after_the_switch(double_quench):
    r = double_quench
    print(
        f"fig5: n_k={r.densities}, errors={r.density_errors}, onsets={r.onset_times}, "
        f"completions={r.completion_times}, R_final={r.final_radii}"
    )
    assert r.n_generations == 2 and r.segments.tolist() == [0, 1]
    # measured n = 4.41e-6 and 1.12e-6 1/um^3 with error bounds 1.0e-7 and 1.6e-7: both clearly > 0
    assert np.all(r.densities > 3 * r.density_errors)
    # the first generation cavitates early (measured 87 s), the second only after the switch at
    # 960 s (measured onset 986 s, last crossing 1034 s)
    assert r.onset_times[0] < 960.0 < r.onset_times[1] < r.completion_times[1] <= r.t_final
    # bidisperse as in Fig. 5: measured 9.2 and 5.5 um; the ratio 1.67 is far from 1
    assert r.final_radii[0] > 1.3 * r.final_radii[1] > 1.3 * r.params.R_cav


def test_triple_quench_gives_three_generations(triple_quench):
    r = triple_quench
    print(
        f"triple: n_k={r.densities}, errors={r.density_errors}, onsets={r.onset_times}, "
        f"R_final={r.final_radii}, cumulative={r.cumulative_densities}"
    )
    assert r.n_generations == 3 and r.segments.tolist() == [0, 1, 2]
    assert np.all(r.densities > 3 * r.density_errors)  # measured ratios > 13
    assert r.onset_times[0] < 960.0 < r.onset_times[1] < 1100.0 < r.onset_times[2]
    # "increasingly more droplets cavitating" (SI Fig. [Triple_quench]) holds for the cumulative
    # density, measured 2.39e-6, 3.19e-6, 6.77e-6 1/um^3
    assert np.all(np.diff(r.cumulative_densities) > 0.0)
    # Per generation the model does NOT increase monotonically: measured n_2 = 0.80e-6 < n_1 = 2.39e-6
    # < n_3 = 3.58e-6. The 4 alpha0 segment lasts only 140 s here (the SI prints no switch times; the
    # preset's 1100 s cuts it at half its natural length) and approximation 1 of
    # elastocav.reduced.generations makes n_k (k >= 2) a lower estimate. Pinned so a change is noticed.
    assert r.densities[1] < r.densities[0] < r.densities[2]
    # three sizes, the oldest largest: measured 10.8, 6.2, 4.2 um
    assert r.final_radii[0] > r.final_radii[1] > r.final_radii[2] > r.params.R_cav


@pytest.mark.parametrize("fixture", ["double_quench", "triple_quench"])
def test_final_radii_close_the_material_balance(fixture, request):
    r = request.getfixturevalue(fixture)
    protocol = CoolingProtocol.from_parameters(r.params)
    target = protocol.c_sat(r.onset_times[0]) - r.params.c_final
    # a handful of terms of size ~1e-2 summed and one brentq at xtol 1e-15: round-off
    assert r.balance_error < 1e-13
    assert _held_material(r) == pytest.approx(target, rel=1e-13)


def test_a_slower_second_rate_gives_no_second_generation(double_quench):
    params = get_preset("fig5_double_quench")
    slow = params.replace(rate_changes=((960.0, params.alpha / 4.0),))
    r = solve_generations(slow, **COARSE)
    assert r.n_generations == 1
    # the count after the switch stays below its earlier maximum, so the truncated roots agree to the
    # root's precision (1e-4 in log n per root)
    assert r.cumulative_densities[1] == pytest.approx(r.cumulative_densities[0], rel=3e-4)
    # the same first segment gives the same first generation, which now takes up everything and
    # grows larger than under the faster protocol, where it shares with generation 2 (measured 9.38
    # vs 9.22 um)
    # (the two runs differ in t_final and so in dt_max = t_final/50: agreement within the resolution
    # error bound, measured 1.6e-4 relative)
    assert r.densities[0] == pytest.approx(double_quench.densities[0], abs=r.density_errors[0])
    assert r.final_radii[0] > double_quench.final_radii[0]


def test_a_second_rate_must_be_high_enough():
    # SI "Temperature protocol changes": a new group cavitates "if the new rate is high enough".
    # With the Fig. 5 parameters and the switch at 960 s the measured threshold lies between 2.5
    # and 3 times the first rate (at 3: n_2 = 1.6e-7, just above its error bound 1.5e-7); doubling
    # the rate is clearly below it and its cumulative density does not move (root precision 1e-4)
    params = get_preset("fig5_double_quench")
    r = solve_generations(params.replace(rate_changes=((960.0, 2.0 * params.alpha),)), **COARSE)
    assert r.n_generations == 1
    assert r.cumulative_densities[1] == pytest.approx(r.cumulative_densities[0], rel=3e-4)


def test_bad_sharing_is_refused():
    with pytest.raises(ValueError, match="sharing="):
        solve_generations(get_preset("fig3_breakage"), sharing="volume")


def test_the_fast_path_gives_the_standard_generations(double_quench):
    """solve_generations(fast=True) runs the same cells by the fast path (run_cell_fast: the same
    accepted and rejected steps, N(t) to round-off, tests/reduced/test_fast.py) through the same
    brentq searches: the same cell runs are visited and every number agrees to round-off.
    Measured on the Fig. 5 double and the SI triple quench: at 16 cells densities, radii and
    times within 5e-12 relative, the density error bounds (differences of two roots) within
    3e-11; at 24 cells within 6e-11 (bench/bench_reduced.md). Tolerance 1e-8 (150x): far below the roots' tolerance (1e-4 in log n), which a changed
    step rule, law call or root condition would exceed, and a different visit count fails."""
    fast = solve_generations(get_preset("fig5_double_quench"), **COARSE, fast=True)
    std = double_quench
    assert fast.n_generations == std.n_generations == 2
    assert fast.evaluations == std.evaluations
    assert fast.segments.tolist() == std.segments.tolist()
    for name in (
        "cumulative_densities",
        "cumulative_densities_coarse",
        "densities",
        "density_errors",
        "onset_times",
        "completion_times",
        "final_radii",
    ):
        np.testing.assert_allclose(getattr(fast, name), getattr(std, name), rtol=1e-8, err_msg=name)


def test_the_fast_path_refuses_the_inner_boundary_it_does_not_run():
    from elastocav.reduced import InnerBoundary

    params = get_preset("fig5_double_quench")
    with pytest.raises(ValueError, match="fast path runs the moving inner boundary only"):
        solve_generations(params, **COARSE, inner=InnerBoundary.FIXED_AT_R_CAV, fast=True)


def test_the_fast_cell_runs_of_the_generations_take_up_material_where_asked():
    """With uptake the generations' fast cell runs are run_cell_fast(uptake=True): N(t), its
    running maximum and t_cav of simulate_cell(uptake=True) to round-off (run_cell_fast's own
    tolerance with uptake, tests/reduced/test_fast.py: 1e-9 for N_max and t_cav; measured here
    to 1e-12), and distinguishable from the run without uptake (the held material depletes the
    field a little more: N_max 1.5e-3 lower at this n, 1e6 times the agreement's tolerance)."""
    from elastocav.reduced import InnerBoundary
    from elastocav.reduced.generations import _CellRuns

    params = get_preset("fig5_double_quench")
    log_n = math.log(5e-6)
    args = (params, 8, 3e-2, InnerBoundary.MOVING)
    fast = _CellRuns(*args, True, fast=True).run(log_n)
    std = _CellRuns(*args, True).run(log_n)
    assert fast.t_cav == pytest.approx(std.t_cav, rel=1e-9)
    np.testing.assert_allclose(fast.times, std.times, rtol=1e-9)
    np.testing.assert_allclose(fast.N_max, std.N_max, rtol=1e-9)
    without = _CellRuns(*args, False, fast=True).run(log_n)
    assert abs(without.N_max[-1] / fast.N_max[-1] - 1) > 1e-4


@pytest.mark.slow
def test_the_fast_path_gives_the_standard_generations_with_uptake():
    """As without uptake (above), measured 3.7e-11 at 8 cells (the standard path takes ~10 s)."""
    params = get_preset("fig5_double_quench")
    setting = {"n_cells": 8, "rtol": 3e-2, "uptake": True}
    fast = solve_generations(params, **setting, fast=True)
    std = solve_generations(params, **setting)
    assert fast.n_generations == std.n_generations == 2
    assert fast.evaluations == std.evaluations
    for name in ("densities", "density_errors", "onset_times", "completion_times", "final_radii"):
        np.testing.assert_allclose(getattr(fast, name), getattr(std, name), rtol=1e-8, err_msg=name)
