"""The field step on its own: exact conservation, geometric conservation, positivity, grid."""

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.reduced.dynamics import (
    compute_bdf_coefficients,
    make_held_material,
    solve_field_step,
)
from elastocav.reduced.grid import compute_faces, compute_shell_volumes


def _random_step(rng, n_cells=20):
    R0 = rng.uniform(0.1, 3.0)
    L = R0 * rng.uniform(3.0, 100.0)
    R1 = R0 * (1 + rng.uniform(-0.05, 0.2))
    R2 = R1 * (1 + rng.uniform(-0.05, 0.2))
    faces = [compute_faces(R, L, n_cells) for R in (R0, R1, R2)]
    c = [rng.uniform(0.03, 0.08, n_cells) for _ in range(2)]
    dt_prev, dt = rng.uniform(1e-3, 30.0, 2)
    return faces, c, dt_prev, dt


@pytest.mark.parametrize("trial", range(20))
def test_bdf2_step_conserves_material_to_round_off(rng, trial):
    faces, c, dt_prev, dt = _random_step(rng)
    a0, a1, a2 = compute_bdf_coefficients(dt, dt_prev)
    history = ((c[1], faces[1]), (c[0], faces[0]))
    M_n, M_m = 3.0, 2.5
    c_new, loss = solve_field_step(history, faces[2], 0.05, dt, 50.0, (a0, a1, a2))
    contents = [
        float(np.dot(ci, compute_shell_volumes(f))) for ci, f in zip(c, faces[:2], strict=True)
    ]
    new = float(np.dot(c_new, compute_shell_volumes(faces[2])))
    M_new = (loss - a1 * M_n - a2 * M_m) / a0
    # the multistep identity a0 T' + a1 T + a2 T_prev = 0 for the total T = field + droplet; round-off
    # of sums of ~20 terms with dt D/h^2 up to 1e7: 1e-12 of the total
    total = [contents[0] + M_m, contents[1] + M_n, new + M_new]
    assert abs(a0 * total[2] + a1 * total[1] + a2 * total[0]) < 1e-12 * total[1]


def test_uniform_field_stays_uniform_on_a_moving_grid(rng):
    # geometric conservation: the swept volumes make V c consistent with the moved cells
    faces, _, dt_prev, dt = _random_step(rng)
    c0 = 0.07
    coefficients = compute_bdf_coefficients(dt, dt_prev)
    history = ((np.full(20, c0), faces[1]), (np.full(20, c0), faces[0]))
    c_new, _ = solve_field_step(history, faces[2], c0, dt, 50.0, coefficients)
    np.testing.assert_allclose(c_new, c0, rtol=1e-12)


def test_backward_euler_keeps_concentrations_positive(rng):
    faces, c, _, dt = _random_step(rng)
    spiky = np.where(rng.random(20) < 0.5, 1e-12, c[0])
    c_new, _ = solve_field_step(((spiky, faces[0]),), faces[1], 0.0, 1e3 * dt, 50.0)
    # an M-matrix with non-negative right-hand side gives a non-negative solution
    assert np.all(c_new >= 0.0)


def test_uptake_step_conserves_material(rng):
    params = get_preset("fig2_breakage")
    faces, c, _, dt = _random_step(rng)
    c_sat_old, c_sat_new = 0.068, 0.0679
    held_old, held_new = (
        make_held_material(params, c_sat_old),
        make_held_material(params, c_sat_new),
    )
    contents_old = c[0] + held_old(c[0])[0]
    c_new, loss = solve_field_step(
        ((contents_old, faces[0]),), faces[1], 0.069, dt, 50.0, held=held_new, c_guess=c[0]
    )
    before = float(np.dot(contents_old, compute_shell_volumes(faces[0])))
    after = float(np.dot(c_new + held_new(c_new)[0], compute_shell_volumes(faces[1])))
    # Newton to |dc| < 1e-15 |c|, then round-off as above
    assert abs(after + loss - before) < 1e-12 * before


def test_grid_is_geometric_and_spans_the_cell():
    faces = compute_faces(0.5, 40.0, 16)
    assert faces[0] == 0.5 and faces[-1] == 40.0
    ratios = faces[1:] / faces[:-1]
    np.testing.assert_allclose(ratios, (40.0 / 0.5) ** (1 / 16), rtol=1e-13)
    vol = compute_shell_volumes(faces)
    assert vol.sum() == pytest.approx(4 * np.pi / 3 * (40.0**3 - 0.5**3), rel=1e-14)
