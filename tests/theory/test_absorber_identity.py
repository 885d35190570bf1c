"""The absorber model's answers are those of the implementation before its speed-up.

Reference: tests/theory/data/absorber_identity.json, written by ``python bench/absorber_identity.py``
at commit 9e17aa4 (theory/ unmodified; the absorber model as landed in 3d5faae/f90e80d) -- before
its speed-up (closed-form radii in the residual, density._depletion_root; a float fast path for one
point, density._residual_float; cached cavitation times and a leaner uptake loop in
:mod:`elastocav.theory.absorber`). It holds every preset, every point of the frozen
reference-ensemble design (40) and a 5 x 4 vectorised sweep. Measured after the speed-up: every
stored value reproduced to <= 1.8e-15 relative.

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

#: The calibrated constants of the model when the reference was written (commit 9e17aa4); they
#: were refitted since (batch 4's periodic boxes, theory/absorber.py), which changes the answers
#: but not the implementation this test guards, so it runs the model at the stored constants.
STORED_PHI = 0.182
STORED_POLYDISPERSITY = 0.114


@pytest.fixture(autouse=True)
def _stored_constants(monkeypatch):
    import elastocav.theory.absorber as absorber

    monkeypatch.setattr(absorber, "POLYDISPERSITY", STORED_POLYDISPERSITY)


#: Fields of DensityPrediction added after the reference was stored: ``polydispersity`` (the
#: absorber model reports the constant its Eq. [A5] assumes; tests/theory/test_polydispersity.py).
NEW_FIELDS = {"polydispersity"}


def _compare(now: dict, stored: dict, where: str) -> None:
    assert set(now) - NEW_FIELDS == set(stored) - {"params"}, where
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
    _compare(GEN.record(PRESETS[name], STORED_PHI), DATA["presets"][name], name)


def test_design_points_unchanged():
    for point_id, stored in DATA["design_points"].items():
        _compare(GEN.record(Parameters.from_dict(stored["params"]), STORED_PHI), stored, point_id)


def test_vectorised_sweep_unchanged():
    stored = DATA["sweep"]
    now = GEN.sweep(STORED_PHI)
    assert np.array_equal(now["alpha"], stored["alpha"])
    np.testing.assert_allclose(now["n"], stored["n"], rtol=RTOL, atol=0)


def test_one_point_residual_is_the_vectorised_one():
    """The float fast path of the self-consistency residual (one point, density._residual_float,
    which the root finder calls) against the vectorised _residual on the same points: the same
    equations in float instead of 1-element numpy arithmetic, so round-off apart (1e-12 on G + 1,
    whose terms are of order one; ulp-level differences of exp/log between libm and numpy)."""
    from elastocav.theory import density

    rng = np.random.default_rng(7)
    base = Parameters()
    checked = 0
    for _ in range(200):
        p = base.replace(
            alpha=10 ** rng.uniform(-7, -3),
            D=10 ** rng.uniform(0, 3),
            R_cav=10 ** rng.uniform(-0.5, 0.7),
            eta_over_m=10 ** rng.uniform(2, 7) * base.E,
            m=10 ** rng.uniform(-5, -3),
        )
        a = density._flat(p)
        for n in p.m * 10 ** rng.uniform(-8, 0, size=3):
            for linear in (False, True):
                one = density._residual(np.array([n]), a, linear)
                pair = density._residual(np.array([n, n]), density._flat(p, m=[p.m, p.m]), linear)
                assert np.size(a.alpha) == 1 and one.shape == (1,)
                assert one[0] + 1 == pytest.approx(pair[0] + 1, rel=1e-12, abs=1e-12)
                checked += 1
    assert checked == 1200


def test_one_point_depletion_root_is_the_vectorised_one():
    from elastocav.theory import density

    L, k, R = 40.0, 3e-8, 1.5
    top = float(density._depletion(np.array(L), L, k, R))
    for frac in (0.0, 1e-9, 1e-3, 0.3, 0.9, 1.0 - 1e-9):
        target = frac * top
        vec = float(density._depletion_root(np.array(target), L, k, R, R, L))
        assert density._depletion_root_float(target, L, k, R, R, L) == pytest.approx(vec, rel=1e-14)
        # and it is the root: Delta(r) = target
        assert float(density._depletion(np.array(vec), L, k, R)) == pytest.approx(
            target, rel=1e-9, abs=1e-12 * top
        )
