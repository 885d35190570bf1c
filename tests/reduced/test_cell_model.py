"""Cell model: conservation, convergence to the SI steady profile, long-term growth law, storage."""

import math

import numpy as np
import pytest

from elastocav import Parameters, get_preset
from elastocav.reduced import CellResult, InnerBoundary, simulate_cell

# The scheme conserves material algebraically; what remains is round-off of ~1e-16 per operation,
# accumulated over a few hundred steps on sums of ~100 terms with some cancellation. 1e-10 is the
# issue's requirement and leaves four orders of magnitude for that.
BALANCE_TOL = 1e-10


def si_steady_profile(params: Parameters, L: float, r: np.ndarray, t: float) -> np.ndarray:
    """SI Eq. [phi_of_r] for a constant rate, c_sat = c0 - alpha t (written here, independently)."""
    p = math.exp(params.P_inf / params.c_in_kT)
    a, D, Rc = params.alpha, params.D, params.R_cav
    c_sat = params.c0 - a * t
    return p * (c_sat + a / (6 * D) * (Rc**2 - r**2) + a * L**3 / (3 * D) * (1 / Rc - 1 / r))


@pytest.mark.parametrize(
    ("preset", "inner", "held"),
    [
        ("fig2_breakage", InnerBoundary.MOVING, True),
        ("fig3_breakage", InnerBoundary.FIXED_AT_R_CAV, True),
        ("fig2_breakage", InnerBoundary.MOVING, False),
        ("fig5_double_quench", InnerBoundary.MOVING, True),
        ("si_triple_quench", InnerBoundary.FIXED_AT_R_CAV, False),
    ],
)
def test_material_is_conserved_to_round_off(preset, inner, held):
    result = simulate_cell(
        get_preset(preset), 5e-6, n_cells=24, inner=inner, held_before_cavitation=held
    )
    assert result.stop_reason == "t_end reached"
    assert result.balance_error < BALANCE_TOL
    # the droplet's content equals c_in 4 pi R^3/3 up to the secant tolerance (1e-14 of the total)
    assert result.droplet_mismatch < BALANCE_TOL
    assert math.isfinite(result.t_cav)
    assert np.all(np.diff(result.N_max) >= 0.0)


def test_profile_converges_to_si_steady_profile_at_second_order():
    params = get_preset("fig2_breakage")
    # n = 1e-4: L = 13.4 R_cav, so the slowest mode decays in V/(4 pi D R_cav) ~ 16 s and the
    # profile at t = 800 s (700 s after cavitation) is steady to ~exp(-40): only the spatial error
    # remains. Time errors vanish too, because the steady solution is linear in t, which BDF2
    # integrates exactly.
    t = 800.0
    cells = np.array([16, 32, 64, 128])
    try:
        from elastocav.theory import steady_profile as theory_profile
    except ImportError:  # the theory's version is optional here
        theory_profile = None
    errors = []
    for n_cells in cells:
        res = simulate_cell(
            params,
            1e-4,
            n_cells=int(n_cells),
            inner=InnerBoundary.FIXED_AT_R_CAV,
            snapshot_times=[t],
            rtol=1e-4,
        )
        r, c = res.snapshot_r[0], res.snapshot_c[0]
        exact = si_steady_profile(params, res.L, r, t)
        if theory_profile is not None:
            # the theory's implementation of the same equation (an independent transcription)
            np.testing.assert_allclose(theory_profile(r, t, 1e-4, params), exact, rtol=1e-13)
        errors.append(np.max(np.abs(c - exact)) / np.ptp(exact))
    order = -np.polyfit(np.log(cells), np.log(errors), 1)[0]
    # cell-centred finite volumes on a smooth geometric grid are second order; 0.2 covers the
    # pre-asymptotic bend of the coarsest grid (measured: 2.03)
    assert abs(order - 2.0) < 0.2, (order, errors)
    # measured 2.3e-4 at 128 cells; the bound is twice that, so a loss of accuracy shows up
    assert errors[-1] < 5e-4


def test_late_growth_follows_the_material_balance_of_eq_droplet_long_term_growth():
    params = get_preset("fig2_breakage")
    n = 1e-4
    res = simulate_cell(params, n, n_cells=24, inner=InnerBoundary.FIXED_AT_R_CAV)
    V = 4 * np.pi / 3 * res.R**3
    late = res.times > 0.5 * res.times[-1]
    slope = np.polyfit(res.times[late], V[late], 1)[0]
    # With the absorbing radius fixed, the field of volume 1/n - V_cav loses p alpha per unit volume
    # and time once steady, all of it into the droplet: dV/dt = p alpha (1/n - V_cav) / c_in. This
    # is Eq. [Droplet_long_term_growth] with the factor p = exp(P_inf / c_in kT) that the paper
    # drops. Tolerance 1e-3: the steady offset of the profile builds up with the decay time V/(4 pi
    # D R_cav) ~ 16 s (n = 1e-4), which is e^-20 by t_final/2; what remains is the time and space
    # discretisation of the fitted slope (measured: see the assertion message).
    p = math.exp(params.P_inf / params.c_in_kT)
    expected = p * params.alpha * (1 / n - 4 * np.pi / 3 * params.R_cav**3) / params.c_in
    assert slope == pytest.approx(expected, rel=1e-3), slope / expected - 1


def test_moving_droplet_approaches_eq_droplet_long_term_growth():
    params = get_preset("fig3_breakage")
    n = 4e-6
    res = simulate_cell(params, n, n_cells=24)
    V = 4 * np.pi / 3 * res.R**3
    law = 4 * np.pi / 3 * params.R_cav**3 + params.alpha * (res.times - res.t_cav) / (
        n * params.c_in
    )
    ratio = V[-1] / law[-1]
    late = res.times > 0.5 * res.times[-1]
    slope = np.polyfit(res.times[late], V[late], 1)[0] / (params.alpha / (n * params.c_in))
    # The paper's law is the leading term. Exact late-time balance: (c_in - c) dV/dt = p alpha (1/n - V)
    # + (material released by the depletion zone), so the slope ratio is p / (1 - c/c_in) ~ 1.077
    # (p = 1.014, c/c_in ~ 0.058), times 1 - nV ~ 0.98, plus the release of the 1/r part of the
    # profile, whose amplitude alpha L^3 / (3 D R) shrinks as R grows (a few %): measured 1.100. The
    # volume itself also carries the initial excess c0 - c_eq(P_inf) (< 1%): measured ratio 1.069.
    # Bounds: the leading factors of that balance, p / (1 - c/c_in) (1 - nV) with c = c_eq(P_inf) at
    # t_final and this run's final V, are a lower bound (computed here: 1.056); the release of the
    # 1/r part adds the rest (measured 4.4 %), allowed up to 6 %. The volume's excess over the law
    # accrues at most at the late slope's excess (the early slope is closer to the law).
    p = math.exp(params.P_inf / params.c_in_kT)
    c_end = p * params.c_final
    balance = p / (1 - c_end / params.c_in) * (1 - n * V[-1])
    assert balance < slope < 1.06 * balance, (slope, balance)
    assert 1.0 < ratio < slope, ratio


def test_save_and_load_give_back_an_equal_result(tmp_path):
    res = simulate_cell(
        get_preset("fig5_double_quench"),
        3e-6,
        n_cells=12,
        rtol=1e-2,
        snapshot_times=[0.0, 500.0, 1000.0],
    )
    assert res.snapshot_c.shape == (3, 12)
    path = tmp_path / "cell.h5"
    res.save(path)
    back = CellResult.load(path)
    assert back == res
    assert back.params == res.params
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n": 0.0}, "n="),
        ({"n": 1.0}, "n="),
        ({"n": float("nan")}, "n="),
        ({"n": 1e-5, "n_cells": 2}, "n_cells="),
        ({"n": 1e-5, "P_cav": 1e3}, "P_cav="),
        ({"n": 1e-5, "rtol": 0.0}, "rtol="),
        ({"n": 1e-5, "t_end": -1.0}, "t_end="),
        ({"n": 1e-5, "snapshot_times": [1e9]}, "snapshot_times="),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        simulate_cell(Parameters(), **kwargs)


def test_neo_hookean_cell_refuses_the_breakage_uptake_and_foreign_thresholds():
    nh = get_preset("fig2_neo_hookean")
    with pytest.raises(ValueError, match=r"uptake=True.*'neo-hookean'"):
        simulate_cell(nh, 1e-5, uptake=True)
    with pytest.raises(ValueError, match=r"P_cav=186000.0.*R_cav"):  # a pressure is no mesh size
        simulate_cell(nh, 1e-5, P_cav=186e3)


def test_moving_grid_self_converges_at_second_order():
    # No closed form exists with the absorber moving; successive differences of refinements by 2
    # shrink by 2^order. rtol 1e-5 keeps the time error (~1e-4 in N, measured against 1e-6) below
    # the finest spatial difference (2e-3 in N, 1e-4 um in R).
    params = get_preset("fig3_breakage")
    runs = [simulate_cell(params, 3.85e-6, n_cells=k, rtol=1e-5) for k in (8, 16, 32, 64)]
    for values in ([r.R[-1] for r in runs], [r.N_max[-1] for r in runs]):
        diffs = np.abs(np.diff(values))
        orders = np.log2(diffs[:-1] / diffs[1:])
        # measured 2.01, 2.01 (R at t_final) and 2.10, 1.96 (max crossings)
        assert np.all(np.abs(orders - 2.0) < 0.3), orders


@pytest.mark.parametrize("held", [True, False])
def test_mesh_breaks_when_the_droplet_reaches_R_cav(held):
    """Eq. [Breakage_model]: the mesh breaks at R = R_cav. The last state before the break is within
    the event resolution of R_cav: the event is located to dt_event = 1e-5 t_final = 8.5 ms, and
    the held droplet grows by ~0.015 um/s there ((R_cav - ell) c_in kT/P_cav d log(c/c_sat)/dt
    ~ 0.9 * 59 * 2.8e-4 /s), so it is short of R_cav by ~1e-4 um (measured 1.1e-5 um); allowed
    1e-3 um. From the break on the radius only grows (P drops to P_inf)."""
    params = get_preset("fig2_breakage")
    res = simulate_cell(params, 1e-5, n_cells=12, rtol=1e-3, held_before_cavitation=held)
    before = res.R[res.times <= res.t_cav]
    after = res.R[res.times > res.t_cav]
    assert params.R_cav - 1e-3 < before[-1] <= params.R_cav
    assert np.all(before < params.R_cav * (1 + 1e-12)) and after[0] > before[-1]
    assert np.all(np.diff(after) > 0) and after[-1] > 2 * params.R_cav
