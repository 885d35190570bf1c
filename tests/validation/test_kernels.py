"""Lattice self-potentials and the exact diffusion propagator against analytic limits."""

import math

import numpy as np
import pytest

from elastocav.validation import kernels
from elastocav.validation.grid import Box, laplacian, make_propagator
from elastocav.validation.kernels import (
    WATSON_G0,
    autocorrelation,
    compute_flat,
    compute_gaussian_weights,
    compute_history_potential,
    compute_self_potential,
    fold_indices,
)
from tests.extras import require


def test_point_kernel_self_potential_is_watsons_integral():
    a = autocorrelation(np.ones((1, 1)))
    # 1e-8: the log-trapezoid quadrature is spectrally accurate; Watson's constant has 10 digits
    assert compute_self_potential(a, a, a)[0] == pytest.approx(WATSON_G0, rel=1e-8)


def test_wide_gaussian_tends_to_continuum_self_potential():
    # continuum: two Gaussians of width s overlap into width s sqrt(2): g = 1 / (4 pi^1.5 s)
    s = 6.0
    _, w = compute_gaussian_weights(np.array([3.3]), np.array([s]), half_width=int(5 * s))
    a = autocorrelation(w)
    g = compute_self_potential(a, a, a)[0]
    # 1e-3: lattice corrections are O((1/s)^2) ~ 3e-2 times a small coefficient; cut at 5 s is exact
    assert g == pytest.approx(1.0 / (4.0 * math.pi**1.5 * s), rel=1e-3)


def test_history_potential_tends_to_steady_value_and_decreases_with_dt():
    _, w = compute_gaussian_weights(np.array([0.2, 7.0]), np.array([1.0, 2.5]), half_width=5)
    a = autocorrelation(w)
    g = compute_self_potential(a, a, a)
    small = compute_history_potential(a, a, a, 1e-5, g)
    # 1e-4: the difference to g is ~ tau * w.w / 2 = O(1e-5) relative
    np.testing.assert_allclose(small, g, rtol=1e-4)
    values = [compute_history_potential(a, a, a, tau, g) for tau in (0.1, 1.0, 10.0)]
    assert np.all(np.diff(values, axis=0) < 0)
    assert np.all(values[-1] > 0)


def test_a_kernels_quadrature_does_not_depend_on_its_batch():
    # checkpoint/resume repeats the uninterrupted arithmetic only if a kernel's self-potential
    # (and a pair's potential) is the same bits whether it is computed alone, in a batch of the
    # kernels that just changed or with all of them (kernels._overlap: einsum, not BLAS)
    rng = np.random.default_rng(5)
    n = 3000
    for half_width in (2, 4, 8):
        _, w = compute_gaussian_weights(
            rng.uniform(0, 1, n), rng.uniform(0.5, 0.45 * half_width, n), half_width=half_width
        )
        a = autocorrelation(w)
        together = compute_self_potential(a, a, a)
        some = compute_self_potential(a[::7], a[::7], a[::7])
        alone = [
            compute_self_potential(a[k : k + 1], a[k : k + 1], a[k : k + 1])[0]
            for k in (0, 1, 2999)
        ]
        np.testing.assert_array_equal(some, together[::7])
        np.testing.assert_array_equal(alone, together[[0, 1, 2999]])


def test_fold_indices_mirror_and_wrap():
    j = np.array([-2, -1, 0, 4, 5, 6])
    np.testing.assert_array_equal(fold_indices(j, 5, periodic=False), [1, 0, 0, 4, 4, 3])
    np.testing.assert_array_equal(fold_indices(j, 5, periodic=True), [3, 4, 0, 4, 0, 1])


@pytest.mark.parametrize("periodic", [False, True])
def test_propagator_matches_taylor_series_of_the_7_point_laplacian(rng, periodic):
    box = Box(length=12.0, spacing=1.0, periodic=periodic)
    c = rng.random(box.shape)
    D, dt = 2.0, 1e-5
    propagate = make_propagator(box, D)
    lap = laplacian(c, box)
    taylor = c + D * dt * lap + 0.5 * (D * dt) ** 2 * laplacian(lap, box)
    # 1e-10: remainder (D dt |lambda|)^3 / 6 with |lambda| <= 12 is ~ 2e-12 (plus FFT rounding)
    np.testing.assert_allclose(propagate(c, dt), taylor, atol=1e-10)
    # the k = 0 mode is exact: total material is kept to rounding
    assert propagate(c, 50.0).sum() == pytest.approx(c.sum(), rel=1e-13)


def _random_kernels(seed, N=300, n=20, K=3):
    """Folded flat indices and weight products of N Gaussian kernels in an n^3 no-flux grid."""
    rng = np.random.default_rng(seed)
    p = rng.random((N, 3)) * n - 0.5
    s = rng.uniform(1.0, 1.5, N)
    js, ws = zip(*(compute_gaussian_weights(p[:, d], s, K) for d in range(3)), strict=True)
    return compute_flat(*js, *ws, n, False)


def test_compiled_scatter_is_the_numpy_one():
    require("numba")  # the compiled path must be the one tested (extra 'fast', in 'dev')
    flat, wprod = _random_kernels(0)
    rng = np.random.default_rng(1)
    amounts = rng.normal(size=len(flat))
    amounts[::7] = 0.0  # rows that scatter nothing (padding, masked rows) are skipped
    # into zeros (the first group of a scatter): the sums of bincount, in its order, to the bit
    compiled, reference = np.zeros(20**3), np.zeros(20**3)
    kernels.scatter_add(compiled, flat, wprod, amounts)
    kernels.scatter_add_numpy(reference, flat, wprod, amounts)
    np.testing.assert_array_equal(compiled, reference)
    # onto a field (a later group): numpy adds each cell's group sum, the compiled loop adds the
    # products one by one -- the same n + 1 terms of a cell summed in another order, so they
    # differ by at most 2 n eps (|field| + sum of |products|) (the standard bound of each order)
    field = rng.random(20**3)
    compiled, reference = field.copy(), field.copy()
    kernels.scatter_add(compiled, flat, wprod, amounts)
    kernels.scatter_add_numpy(reference, flat, wprod, amounts)
    n = np.bincount(flat.ravel(), minlength=field.size) + 1
    size = field + np.bincount(
        flat.ravel(), weights=np.abs(amounts[:, None] * wprod).ravel(), minlength=field.size
    )
    assert np.all(np.abs(compiled - reference) <= 2 * n * np.finfo(float).eps * size)
    assert not np.array_equal(compiled, field)  # something was added
    # what is scattered is what the amounts were (material conservation)
    assert kernels.scatter(field.size, flat, wprod, amounts).sum() == pytest.approx(amounts.sum())


def test_compiled_gather_is_the_numpy_one_to_rounding():
    require("numba")
    flat, wprod = _random_kernels(2)
    assert flat.dtype == np.int32  # a 20^3 grid: the compact indices
    field = np.random.default_rng(3).random(20**3) + 0.5  # concentrations: positive
    compiled = kernels.gather(field, flat, wprod)
    reference = kernels.gather_numpy(field, flat, wprod)
    # the two sum the same M = 216 positive products in different orders (einsum by SIMD
    # lanes): each sum's rounding error is below M eps of it, 216 * 1.1e-16 = 2.4e-14
    np.testing.assert_allclose(compiled, reference, rtol=2.4e-14, atol=0)
    # and a read is a weighted mean: between the smallest and largest value of its cells
    assert np.all(compiled <= field[flat].max(axis=1) * (1 + 1e-15))
    assert np.all(compiled >= field[flat].min(axis=1) * (1 - 1e-15))


def test_compiled_quadratures_are_the_numpy_ones_to_rounding(monkeypatch):
    require("numba")
    rng = np.random.default_rng(4)
    # narrow (the static kernels) and wide kernels, and pairs (cross-correlations, wider rows)
    rows = []
    for s, K in ((1.0, 2), (2.7, 6)):
        a = [
            autocorrelation(compute_gaussian_weights(rng.random(50) * 9, np.full(50, s), K)[1])
            for _ in range(3)
        ]
        rows.append(a)
    ja, wa = compute_gaussian_weights(rng.random(40) * 9, np.full(40, 1.0), 2)
    jb, wb = compute_gaussian_weights(rng.random(40) * 9, np.full(40, 2.7), 6)
    c = kernels.cross_correlation(ja[:, 0], wa, jb[:, 0], wb)
    rows.append([c, c[::-1].copy(), c])

    def quadratures():
        out = []
        for a in rows:
            g = compute_self_potential(*a)
            out += [g, compute_history_potential(*a, 3.7, g)]
            out += list(kernels.compute_step_potentials(*a, 0.8))
        return out

    compiled = quadratures()
    monkeypatch.setattr(kernels, "numba", None)
    reference = quadratures()
    for x, y in zip(compiled, reference, strict=True):
        # the same weighted sums of 160-480 positive terms in another order: within 1e-13 of
        # the value (480 eps = 5e-14 per sum, a few sums per value)
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=0)
