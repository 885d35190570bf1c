"""The compiled grid arithmetic of etd2 (steppers) is bit for bit its numpy expression."""

import numpy as np
import pytest

from elastocav.validation import steppers
from elastocav.validation.grid import Box, SpectralDiffusion
from tests.extras import require


def _grids(dtype, shape=(6, 7, 8)):
    rng = np.random.default_rng(3)

    def one():
        x = rng.normal(size=shape)
        if np.dtype(dtype).kind == "c":
            x = x + 1j * rng.normal(size=shape)
        return x.astype(dtype)

    return one


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.complex128])
def test_fused_etd2_arithmetic_is_bit_for_bit_numpys(dtype):
    require("numba")  # the compiled loops must be the ones tested (extra 'fast', in 'dev')
    one = _grids(dtype)
    real = np.float32 if dtype == np.float32 else np.float64
    spec, s1, s2, spec_a = one(), one(), one(), one()
    em1, phi1, phi2 = (np.abs(_grids(real)()) for _ in range(3))  # the factors are real
    dt = 0.37  # a Python float, as the stepper passes it (numpy then computes in the dtype)
    np.testing.assert_array_equal(
        steppers.etd_predictor(em1, spec, dt, phi1, s1), em1 * spec - dt * phi1 * s1
    )
    increment, modes = steppers.etd_corrector(spec_a, dt, phi2, s2, s1, spec)
    reference = spec_a - dt * phi2 * (s2 - s1)
    np.testing.assert_array_equal(increment, reference)
    np.testing.assert_array_equal(modes, spec + reference)
    if dtype != np.complex128:  # the field's update (float64 field, increment of either dtype)
        field = _grids(np.float64)()
        out = steppers.add_uniform(field, increment, -1.25e-3)
        np.testing.assert_array_equal(out, field + (increment.astype(np.float64) + -1.25e-3))
        assert out.dtype == np.float64
    # a non-contiguous grid takes the numpy expression (the loops run over flat memory)
    strided = spec[:, ::2]
    np.testing.assert_array_equal(
        steppers.etd_predictor(em1[:, ::2], strided, dt, phi1[:, ::2], s1[:, ::2]),
        em1[:, ::2] * strided - dt * phi1[:, ::2] * s1[:, ::2],
    )


def test_transforms_in_place_give_the_same_bits():
    # overwrite=True lets scipy.fft work in the input's memory (etd2 transforms its sinks so)
    for periodic in (False, True):
        sd = SpectralDiffusion(Box(length=24.0, spacing=2.0, periodic=periodic), 50.0, workers=1)
        c = np.random.default_rng(5).normal(size=sd.box.shape)
        spec = sd.forward(c)
        np.testing.assert_array_equal(sd.forward(c.copy(), overwrite=True), spec)
        np.testing.assert_array_equal(sd.inverse(spec.copy(), overwrite=True), sd.inverse(spec))


def test_fused_arithmetic_refuses_grids_of_different_shapes():
    # the loops neither broadcast nor check bounds: a work array of the field's shape given for
    # the modes of a periodic box (n, n, n/2 + 1) would read past the inputs' ends
    spec = np.zeros((4, 4, 3))
    with pytest.raises(ValueError, match="need one shape"):
        steppers.etd_predictor(spec, spec, 0.1, spec, spec, out=np.zeros((4, 4, 4)))
