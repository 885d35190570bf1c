"""Cross-check of the field solver against py-pde (the paper's tool), an optional test-only peer.

Scene: 32 um box, 16^3 cells, no-flux walls, a smooth non-uniform initial field and three fixed
point sinks with constant removal rates s_j (material per volume per time in their cells):

.. math:: \\partial_t c = D\\nabla^2 c - \\sum_j s_j\\,\\mathbb{1}_{\\mathrm{cell}_j}.

py-pde's CartesianGrid with ``{"derivative": 0}`` builds the same 7-point Laplacian with mirrored
ghost cells as :func:`~elastocav.validation.grid.laplacian`, so both codes share one semi-discrete
system: forward Euler steps agree to rounding, and the exact propagator (``fast``) converges to
py-pde's tightly solved reference at first order in dt (Lie splitting of the sinks).
"""

import numpy as np
import pytest

from elastocav.validation.grid import Box, laplacian, make_propagator
from tests.extras import require

pde = require("pde")

L, N, D, T = 32.0, 16, 50.0, 1.0


@pytest.fixture(scope="module")
def scene():
    grid = pde.CartesianGrid([[0.0, L]] * 3, N)
    x = grid.cell_coords
    c0 = 0.06 + 0.01 * np.cos(np.pi * x[..., 0] / L) * np.cos(2 * np.pi * x[..., 1] / L)
    c0 += 0.005 * np.exp(-((x - 10.0) ** 2).sum(axis=-1) / 20.0)
    sink = np.zeros((N, N, N))
    sink[3, 4, 5], sink[10, 12, 8], sink[8, 8, 8] = 2e-3, 1e-3, 3e-3

    class SinkDiffusion(pde.PDEBase):
        """dc/dt = D laplace(c) - sink, no-flux walls; numpy/scipy backends (no numba compile)."""

        def evolution_rate(self, state, t=0):
            return D * state.laplace({"derivative": 0}, backend="scipy") - pde.ScalarField(
                grid, sink
            )

    return grid, c0, sink, SinkDiffusion()


def test_pypde_laplacian_is_ours(scene):
    grid, c0, _, _ = scene
    theirs = pde.ScalarField(grid, c0).laplace({"derivative": 0}, backend="scipy").data
    # the same stencil and ghost cells: rounding only (|lap c| ~ 1e-3 here)
    np.testing.assert_allclose(laplacian(c0, Box(length=L, spacing=L / N)), theirs, atol=1e-15)


@pytest.mark.filterwarnings("ignore::UserWarning")  # py-pde 0.59 deprecates the "explicit" name
def test_field_solver_agrees_with_pypde(scene):
    grid, c0, sink, eq = scene
    box = Box(length=L, spacing=L / N)
    state = pde.ScalarField(grid, c0)
    dt = 1e-3  # D dt / h^2 = 0.0125 < 1/6: stable forward Euler
    euler = eq.solve(state, t_range=T, dt=dt, solver="explicit", backend="numpy", tracker=None)
    c = c0.copy()
    for _ in range(round(T / dt)):
        c = c + D * dt * laplacian(c, box) - sink * dt
    # the same forward Euler on the same semi-discrete system: rounding only (measured 7e-17,
    # the field changes by 1e-2)
    np.testing.assert_allclose(c, euler.data, rtol=0, atol=1e-13)

    reference = eq.solve(
        state, t_range=T, solver="scipy", backend="numpy", tracker=None, rtol=1e-10, atol=1e-12
    ).data
    propagate = make_propagator(box, D)
    dts = [0.004, 0.002, 0.001]
    errors = []
    for step in dts:
        c = c0.copy()
        for _ in range(round(T / step)):
            c = propagate(c - sink * step, step)
        errors.append(np.abs(c - reference).max())
    order = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    # Lie splitting: first order once D lambda_max dt < 1 (here <= 0.6; for larger dt the stiff
    # modes at the sink cells are split at O(1) -- the history sum of the coupling handles that
    # for droplets). Measured order 0.97, error 1.5e-6 at dt = 1e-3 against a change of 1e-2.
    assert 0.85 < order < 1.15
    assert errors[-1] < 3e-6
    # forward Euler (py-pde's and ours) at the same dt: the same order of error (measured 2.6e-6)
    assert np.abs(euler.data - reference).max() < 5e-6
