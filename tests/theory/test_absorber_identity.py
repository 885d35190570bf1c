"""The absorber model's answers are those of the implementation before its speed-up.

Reference: tests/theory/data/absorber_identity.json, written by ``python bench/absorber_identity.py``
at commit 9e17aa4 (theory/ unmodified; the absorber model as landed in 3d5faae/f90e80d) -- before
the scalar fast path of :mod:`elastocav.theory.absorber` and the closed-form radii of
:func:`elastocav.theory.density._increasing_root`. It holds every preset, every point of the
frozen reference-ensemble design (40) and a 5 x 4 vectorised sweep.

Tolerance: the root of the self-consistency relation is converged to 1e-12 in log n (Illinois
regula falsi, :data:`~elastocav.theory.density.RTOL`); a different sequence of iterates or a
residual that differs by round-off (1e-16 relative) ends anywhere within that bracket, so n may
move by up to ~1e-12 relative. The final volume and radius depend on n smoothly, with
sensitivities of order one (R ~ n^(-1/3) from the material balance), and t_bar linearly. A
tolerance of 1e-10 is therefore 100x what a correct reimplementation can differ by, and 1e8 x
smaller than the model's calibration uncertainty (phi to 10 %).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from elastocav.parameters import Parameters
from elastocav.presets import PRESETS

DATA = json.loads((Path(__file__).parent / "data" / "absorber_identity.json").read_text())
RTOL = 1e-10


def _load_generator():
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "bench" / "absorber_identity.py"
    spec = importlib.util.spec_from_file_location("bench_absorber_identity", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GEN = _load_generator()


def _compare(now: dict, stored: dict, where: str) -> None:
    assert set(now) == set(stored) - {"params"}, where
    for key, value in stored.items():
        if key == "params":
            continue
        if isinstance(value, bool) or isinstance(value, str):
            assert now[key] == value, (where, key)
        elif isinstance(value, list):
            assert now[key] == pytest.approx(value, rel=RTOL), (where, key)
        else:
            assert math.isfinite(value), (where, key)
            assert now[key] == pytest.approx(value, rel=RTOL), (where, key)


def test_the_reference_covers_every_preset_and_design_point():
    assert set(DATA["presets"]) == set(PRESETS)
    assert len(DATA["design_points"]) >= 40
    assert not DATA["theory_modified_since_commit"] and len(DATA["git_commit"]) == 40


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_presets_unchanged(name):
    _compare(GEN.record(PRESETS[name]), DATA["presets"][name], name)


def test_design_points_unchanged():
    for point_id, stored in DATA["design_points"].items():
        _compare(GEN.record(Parameters.from_dict(stored["params"])), stored, point_id)


def test_vectorised_sweep_unchanged():
    stored = DATA["sweep"]
    now = GEN.sweep()
    assert np.array_equal(now["alpha"], stored["alpha"])
    np.testing.assert_allclose(now["n"], stored["n"], rtol=RTOL, atol=0)
