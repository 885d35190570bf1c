"""The fast path of the cell model (reduced/fast.py) against the standard path (issue 11)."""

import math

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.protocols import CoolingProtocol
from elastocav.reduced import density_fast, simulate_cell, solve_density_dynamic
from elastocav.reduced import fast as fast_module
from elastocav.reduced.dynamics import (
    compute_bdf_coefficients,
    compute_held_material,
    make_held_material,
    solve_field_step,
)
from elastocav.reduced.fast import compile_kernels, run_cell_fast
from elastocav.reduced.grid import compute_faces, compute_shell_volumes
from elastocav.theory.density import NoCavitationError

#: The standard path's numbers at the Fig. 3 and Fig. 2 Neo-Hookean sets (24 cells, rtol 1e-3),
#: computed once per test session.
_STANDARD: dict = {}
#: The uptake constants of field_step when it runs without uptake (unused there).
_NO_UPTAKE = np.zeros(8)


def _standard(preset: str) -> tuple[float, float]:
    """(n, final radius) of the standard path: solve_density_dynamic and simulate_cell at it."""
    if preset not in _STANDARD:
        params = get_preset(preset)
        n = solve_density_dynamic(params)
        _STANDARD[preset] = (n, float(simulate_cell(params, n, n_cells=24, rtol=1e-3).R[-1]))
    return _STANDARD[preset]


def _field_case(rng, held: bool, bdf2: bool):
    """A random moving-grid step: old levels and a new radius, as the stepper produces them."""
    L, n = 40.0, 24
    R_m, R_n = 1.0 + 0.2 * rng.random(), 1.3 + 0.2 * rng.random()
    R_new = R_n * (1.0 + 0.05 * rng.random())
    c_m, c_n = 1.0 + 0.1 * rng.random(n), 1.0 + 0.1 * rng.random(n)
    dt = 10.0 ** rng.uniform(-2, 2)
    coefficients = compute_bdf_coefficients(dt, 0.7 * dt if bdf2 else None)
    M_n, M_m = 4.0 * R_n**3, 4.0 * R_m**3
    return L, n, R_m, R_n, R_new, c_m, c_n, dt, coefficients, M_n, M_m


@pytest.mark.parametrize("held", [True, False], ids=["held", "dirichlet"])
@pytest.mark.parametrize("bdf2", [True, False], ids=["bdf2", "euler"])
def test_compiled_field_step_is_the_standard_one(held, bdf2):
    """field_step is solve_field_step's arithmetic: same concentrations and loss up to round-off.

    The two differ in the faces (one exp per face instead of two powers: a few ulp), the
    tridiagonal solver (Thomas instead of LAPACK's gttrf) and summation order. The system is an
    M-matrix (condition ~ 1 + dt D / h^2), and one step of refinement brings both to the
    round-off of the fluxes: measured <= 9e-16 relative in c and 6e-16 in the faces. 1e-11 leaves 1000x for the
    condition of these random cases and still fails on any wrong coefficient, which moves c by
    more than 1e-6."""
    compile_kernels()
    rng = np.random.default_rng(11)
    for _ in range(20):
        L, n, R_m, R_n, R_new, c_m, c_n, dt, (a0, a1, a2), M_n, M_m = _field_case(rng, held, bdf2)
        faces = {R: compute_faces(R, L, n) for R in (R_m, R_n, R_new)}
        history = ((c_n, faces[R_n]), (c_m, faces[R_m])) if bdf2 else ((c_n, faces[R_n]),)
        c_b, removed = (0.0, 4.5 * R_new**3) if held else (0.9, None)
        c_std, loss_std = solve_field_step(
            history,
            faces[R_new],
            c_b,
            dt,
            1.0,
            (a0, a1, a2),
            (M_n, M_m),
            removed_to=removed,
        )
        out = (np.empty(n), np.empty(n + 1), np.empty(n))
        old = [fast_module._new_grid(R, L, n) for R in (R_n, R_m)]
        loss = fast_module.field_step(
            c_n, *old[0], c_m, *old[1], bdf2, R_new, L, c_b, dt, 1.0, a0, a1, a2, held,
            0.0 if removed is None else removed, M_n, M_m, *out, False, _NO_UPTAKE, c_n,
        )  # fmt: skip
        scale = float(np.dot(c_n, compute_shell_volumes(faces[R_n])))  # material in the field
        np.testing.assert_allclose(out[0], c_std, rtol=1e-11)
        np.testing.assert_allclose(out[1], faces[R_new], rtol=1e-13)  # exp vs pow: a few ulp
        assert loss == pytest.approx(loss_std, abs=1e-11 * scale)


@pytest.mark.parametrize("held", [True, False], ids=["held", "dirichlet"])
@pytest.mark.parametrize("bdf2", [True, False], ids=["bdf2", "euler"])
def test_compiled_field_step_with_uptake_is_the_standard_one(held, bdf2):
    """With the uptake by sub-cavitation droplets, field_step's Newton iterations are those of
    solve_field_step(held=...): the same concentrations and loss, and _held is
    compute_held_material's closed form (h and dh/dc).

    The concentrations span the Breakage ramp (driving 0 to 1.5 times the highest threshold), so
    h is nonlinear in c. Both Newton iterations stop at |dc| <= 1e-15 |c| and their linear
    solves are round-off apart (test above), so c and the loss agree to the round-off of the
    fluxes: 1e-11 as above; a wrong term of the Jacobian or of the contents moves c by more than
    1e-6. _held evaluates compute_held_material's expressions in the same order: measured 4e-16
    (h) and 7e-16 (dh/dc) relative over 2001 drivings on this ramp; tolerance 1e-12."""
    compile_kernels()
    params = get_preset("fig3_breakage")
    kT, top = params.c_in_kT, params.material.thresholds().high
    rng = np.random.default_rng(5)
    for _ in range(10):
        L, n, R_m, R_n, R_new, _, _, dt, (a0, a1, a2), M_n, M_m = _field_case(rng, held, bdf2)
        c_sat = 0.9 * params.c0
        c_n, c_m = (c_sat * np.exp(1.5 * top * rng.random(n) / kT) for _ in range(2))
        w_n = c_n + compute_held_material(c_n, 1.01 * c_sat, params)[0]
        w_m = c_m + compute_held_material(c_m, 1.02 * c_sat, params)[0]
        faces = {R: compute_faces(R, L, n) for R in (R_m, R_n, R_new)}
        history = ((w_n, faces[R_n]), (w_m, faces[R_m])) if bdf2 else ((w_n, faces[R_n]),)
        c_b, removed = (0.0, 4.5 * R_new**3 * params.c_in) if held else (c_sat * 1.001, None)
        c_std, loss_std = solve_field_step(
            history,
            faces[R_new],
            c_b,
            dt,
            params.D,
            (a0, a1, a2),
            (M_n, M_m),
            removed_to=removed,
            held=make_held_material(params, c_sat),
            c_guess=c_n,
        )
        out = (np.empty(n), np.empty(n + 1), np.empty(n))
        old = [fast_module._new_grid(R, L, n) for R in (R_n, R_m)]
        hp = fast_module._held_constants(params, c_sat)
        loss = fast_module.field_step(
            w_n, *old[0], w_m, *old[1], bdf2, R_new, L, c_b, dt, params.D, a0, a1, a2, held,
            0.0 if removed is None else removed, M_n, M_m, *out, True, hp, c_n,
        )  # fmt: skip
        scale = float(np.dot(w_n, compute_shell_volumes(faces[R_n])))
        np.testing.assert_allclose(out[0], c_std, rtol=1e-11)
        assert loss == pytest.approx(loss_std, abs=1e-11 * scale)
        h, dh = compute_held_material(c_n, c_sat, params)
        compiled = np.array([fast_module._held(c, hp) for c in c_n])
        np.testing.assert_allclose(compiled[:, 0], h, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(compiled[:, 1], dh, rtol=1e-12, atol=1e-15)


def test_field_step_runs_without_numba_to_the_same_numbers():
    """Without numba the same loops run in Python (py_func): the same numbers to the last bits
    (the compiled code does the same operations in the same order; 1e-14 allows LLVM's choice of
    instructions)."""
    if not compile_kernels():
        pytest.skip("numba is not installed: the Python loops are the only path")
    rng = np.random.default_rng(3)
    L, n, R_m, R_n, R_new, c_m, c_n, dt, (a0, a1, a2), M_n, M_m = _field_case(rng, False, True)
    old = [fast_module._new_grid(R, L, n) for R in (R_n, R_m)]
    args = (c_n, *old[0], c_m, *old[1], True, R_new, L, 0.9, dt, 1.0, a0, a1, a2, False, 0.0)
    compiled = (np.empty(n), np.empty(n + 1), np.empty(n))
    python = (np.empty(n), np.empty(n + 1), np.empty(n))
    loss_c = fast_module.field_step(*args, M_n, M_m, *compiled, False, _NO_UPTAKE, c_n)
    loss_p = fast_module.field_step.py_func(*args, M_n, M_m, *python, False, _NO_UPTAKE, c_n)
    assert loss_p == pytest.approx(loss_c, rel=1e-14)
    np.testing.assert_allclose(python[0], compiled[0], rtol=1e-14)


_PURE_PYTHON_RUN = """
import json, sys
from elastocav import get_preset
from elastocav.reduced.fast import run_cell_fast
run = run_cell_fast(get_preset("fig3_breakage"), 4e-6, n_cells=12, rtol=1e-2, uptake=True)
json.dump([run.steps, run.rejected, run.t_cav, run.N_max, run.R.tolist()], sys.stdout)
"""


def test_a_whole_cell_run_without_numba_gives_the_compiled_numbers():
    """With numba's JIT off (NUMBA_DISABLE_JIT=1, as without numba) the time loop, the step and
    the field step run as Python, in another process: the same steps and rejections, and R(t),
    t_cav and N_max to 1e-10 (the same operations in the same order; LLVM may contract or
    reorder a few, and the step control's accept/refuse tests amplify nothing at this level:
    measured 2e-12 in n over a whole density search at the Fig. 3 set). A coarse run with the
    uptake (12 cells, rtol 1e-2: ~2 s in Python) covers every kernel."""
    import json
    import os
    import subprocess
    import sys

    if not compile_kernels():
        pytest.skip("numba is not installed: the Python loops are the only path")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run(
        [sys.executable, "-c", _PURE_PYTHON_RUN],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    steps, rejected, t_cav, N_max, R = json.loads(out)
    run = run_cell_fast(get_preset("fig3_breakage"), 4e-6, n_cells=12, rtol=1e-2, uptake=True)
    assert (steps, rejected) == (run.steps, run.rejected)
    assert t_cav == pytest.approx(run.t_cav, rel=1e-10)
    assert N_max == pytest.approx(run.N_max, rel=1e-10)
    np.testing.assert_allclose(R, run.R, rtol=1e-10)


def test_fast_path_kernels_refuse_a_law_they_do_not_know(softer_breakage):
    """The kernels hold the Breakage and Neo-Hookean pressures; a subclass may change them, so
    their constants are refused (by type, not isinstance) and compiled_law says so."""
    params = softer_breakage
    assert not fast_module.compiled_law(params.material)
    assert fast_module.compiled_law(get_preset("fig3_breakage").material)
    assert fast_module.compiled_law(get_preset("fig2_neo_hookean").material)
    with pytest.raises(ValueError, match=r"Breakage and Neo-Hookean.*solve_density_dynamic"):
        fast_module._run_constants(params, CoolingProtocol.from_parameters(params), False)


def test_fast_path_runs_a_law_its_kernels_do_not_know_by_the_standard_path(softer_breakage):
    """A law outside the kernels runs each cell by simulate_cell, so density_fast (and every
    caller: the runner's "reduced" model, the density model "cell", solve_generations(fast=True))
    gives that law's answer instead of an error. The run is simulate_cell's own (identical
    steps and radii); the density is the standard search's to the tolerance of
    test_fast_density_is_the_standard_one (5e-4, the two root searches' stopping points;
    measured 2e-6 here). Halving the intact pressure moves n by 0.9 % against the Breakage
    law's, so a run that silently used the Breakage kernel fails the last check (2e-3)."""
    params = softer_breakage
    n_std = solve_density_dynamic(params)
    std = simulate_cell(params, n_std, n_cells=24, rtol=1e-3)
    run = run_cell_fast(params, n_std, n_cells=24, rtol=1e-3)
    assert (run.steps, run.rejected, run.stop_reason) == (std.steps, std.rejected, std.stop_reason)
    np.testing.assert_array_equal(run.R, std.R)
    fast = density_fast(params)
    assert fast.n == pytest.approx(n_std, rel=5e-4)
    assert fast.R_final == pytest.approx(float(std.R[-1]), rel=2e-4)
    assert abs(fast.n / density_fast(get_preset("fig3_breakage")).n - 1.0) > 2e-3


@pytest.mark.parametrize("preset", ["fig3_breakage", "fig2_neo_hookean"])
def test_fast_run_takes_the_standard_runs_steps(preset):
    """One cell run: the same step control, so the same accepted and rejected steps, and N_max,
    t_cav and the curve R(t) to round-off. Measured on the Fig. 2/3 Breakage and Fig. 2
    Neo-Hookean sets: identical step counts, |dN_max| <= 8e-12, |dt_cav|/t_cav <= 5e-11 (the
    secant starts elsewhere, so R differs in the last bits, and the cavitation event, located by
    shortening steps, inherits that), and along the curve |dt|/t <= 4e-10, |dR|/R <= 5e-10 (the
    steps after the event start from that time, where R grows fastest). Tolerances 1e-9 for N_max
    and t_cav (20-100x the worst) and 1e-7 along the curve (200x): far below rtol = 1e-3, which a
    changed step rule or law call would show, or a different step count."""
    params = get_preset(preset)
    n = _standard(preset)[0]
    std = simulate_cell(params, n, n_cells=24, rtol=1e-3)
    fast = run_cell_fast(params, n, n_cells=24, rtol=1e-3)
    assert (fast.steps, fast.rejected) == (std.steps, std.rejected)
    assert fast.stop_reason == std.stop_reason == "t_end reached"
    assert fast.N_max == pytest.approx(std.N_max[-1], rel=1e-9)
    assert fast.t_cav == pytest.approx(std.t_cav, rel=1e-9)
    np.testing.assert_allclose(fast.times, std.times, rtol=1e-7)
    np.testing.assert_allclose(fast.R, std.R, rtol=1e-7)


@pytest.mark.parametrize("preset", ["fig3_breakage", "fig2_neo_hookean"])
def test_fast_density_is_the_standard_one(preset):
    """density_fast finds the standard path's n and final radius.

    Both search the root of the same function (to round-off, test above) to 1e-4 in log n,
    brentq in the standard path, a secant / inverse-quadratic search in the fast one, so they may
    stop up to about 2e-4 apart; bench/bench_reduced.md measured max |dn|/n = 2.4e-4 and
    max |dR|/R = 8.0e-5 over the 40 ensemble points and the Fig. 2/3 sets (R ~ n^(-1/3)).
    Tolerances 5e-4 (n) and 2e-4 (R): 2-2.5x the worst measured, 400x below the cell model's
    errors against 3D (20 % median), and any change of the model or of the root condition moves
    n by more than the discretisation error (~1 %)."""
    params = get_preset(preset)
    n_std, R_std = _standard(preset)
    fast = density_fast(params)
    assert fast.n == pytest.approx(n_std, rel=5e-4)
    assert fast.R_final == pytest.approx(R_std, rel=2e-4)
    assert fast.R[-1] == fast.R_final and fast.times[-1] == pytest.approx(params.t_final)
    assert 1 <= fast.evaluations <= 10


def test_fast_run_and_density_with_uptake_are_the_standard_ones():
    """With the uptake (Fig. 3 Breakage set) the fast run takes the standard run's steps, and
    density_fast(uptake=True) finds solve_density_dynamic(uptake=True)'s n: the same tolerances
    and arguments as the two tests above (bench/cell_calibration.md measured the two paths side
    by side at every ensemble point)."""
    params = get_preset("fig3_breakage")
    n_std = solve_density_dynamic(params, uptake=True)
    std = simulate_cell(params, n_std, n_cells=24, rtol=1e-3, uptake=True)
    fast = run_cell_fast(params, n_std, n_cells=24, rtol=1e-3, uptake=True)
    assert (fast.steps, fast.rejected) == (std.steps, std.rejected)
    assert fast.N_max == pytest.approx(std.N_max[-1], rel=1e-9)
    np.testing.assert_allclose(fast.R, std.R, rtol=1e-7)
    d = density_fast(params, uptake=True)
    assert d.n == pytest.approx(n_std, rel=5e-4)
    assert d.R_final == pytest.approx(float(std.R[-1]), rel=2e-4)
    # the uptake matters here (it is not a no-op): n moves by more than the search's tolerance
    assert abs(d.n / density_fast(params).n - 1.0) > 1e-3


def test_fast_path_refuses_uptake_for_a_law_without_it():
    with pytest.raises(ValueError, match="uptake=True"):
        density_fast(get_preset("fig2_neo_hookean"), uptake=True)


@pytest.mark.parametrize("start", [1e-9, 3e-6, 1e-4])
def test_root_search_finds_the_root_from_any_start(start):
    """The search brackets the root from any first density (below, near, above it) and ends at
    the same n to its tolerance: 1e-4 in log n each, so 3e-4 apart at most (see above)."""
    params = get_preset("fig3_breakage")
    reference = density_fast(params).n
    assert density_fast(params, n_start=start).n == pytest.approx(reference, rel=3e-4)


def test_error_estimate_is_the_coarse_root_and_t_end_cuts_the_curve():
    """The error estimate's n_coarse (one secant step from n on the coarse grid) is the coarse
    root search's to 1e-3 of n (the step is <= 5 % in log n; curvature x step^2 below that), and
    t_end shortens the growth curve without moving n."""
    params = get_preset("fig3_breakage")
    d = density_fast(params, error_estimate=True, t_end=0.5 * params.t_final)
    coarse = fast_module._root(params, 12, 2e-3, d.n)[0]
    assert d.n_coarse == pytest.approx(coarse, rel=1e-3)
    assert d.error_estimate == pytest.approx(abs(d.n - coarse) / d.n, abs=1e-3)
    assert d.times[-1] == pytest.approx(0.5 * params.t_final)
    assert d.n == density_fast(params).n


def test_fast_path_refuses_what_the_standard_path_refuses():
    params = get_preset("fig3_breakage")
    with pytest.raises(ValueError, match="n_cells"):
        density_fast(params, n_cells=4)
    with pytest.raises(ValueError, match="rtol"):
        density_fast(params, rtol=0.5)
    with pytest.raises(ValueError, match="parameter n="):
        run_cell_fast(params, 1.0)
    for xtol in (0.0, 0.1, math.nan, True):
        with pytest.raises(ValueError, match=r"parameter xtol=.* outside the allowed range"):
            density_fast(params, xtol=xtol)
    # a quench that cavitates nothing: the shared check (n = 0, nothing to solve for)
    stiff = params.with_stiffness(10e6)
    with pytest.raises(NoCavitationError):
        solve_density_dynamic(stiff)
    with pytest.raises(NoCavitationError):
        density_fast(stiff)
    assert math.isfinite(density_fast(params).n)


@pytest.mark.parametrize("preset", ["fig2_breakage", "fig3_breakage"])
def test_a_looser_root_tolerance_stays_within_it(preset):
    """``xtol`` bounds the root in log n: the search stops where the root lies within xtol of its
    last run (|log N| <= xtol s with |d log N / d log n| >= s), so roots at xtol and at the
    standard 1e-4 differ by at most xtol + 1e-4 in log n; both searches take the same path until
    the looser one stops, so it takes no more runs. At 1e-3 (the density model "cell"'s
    CELL_ROOT_XTOL) measured with the uptake: the Fig. 2 set stops one run earlier (4 -> 3, n
    -4.4e-4), the Fig. 3 set at the same run; at 0.05 both stop 1-2 runs earlier (n within
    5.3e-3), which shows the tolerance is used (run counts can move by one between machines, so
    only the direction is asserted)."""
    params = get_preset(preset)
    tight = density_fast(params, uptake=True)
    for xtol in (1e-3, 0.05):
        loose = density_fast(params, uptake=True, xtol=xtol)
        assert abs(math.log(loose.n / tight.n)) <= xtol + 1e-4
        assert loose.evaluations <= tight.evaluations
    assert loose.evaluations < tight.evaluations
