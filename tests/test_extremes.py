"""The extremes matrix: every model on every corner gives an ordered result or a documented outcome."""

import pytest

from elastocav.app.extremes import CORNERS, MODELS, run_corner
from elastocav.theory.density import density_upper_bound

# documented outcomes other than "ok" (docs/extremes.md): a 10 MPa matrix never cavitates
# (P_cav_min above the largest driving of the quench); a quench of 1.6e6 s does not fit the 3D
# step budget of the matrix
EXPECTED = {
    ("E=10 MPa", "theory"): "no-cavitation",
    ("E=10 MPa", "reduced"): "no-cavitation",
    ("alpha=1e-8 (slow, long)", "3d"): "budget",
}


# The dense corner on the 3D solver holds ~2160 sites in 1728 cells, every kernel overlapping ~340
# others: 688 s of a 1196 s quick suite (loaded machine, before the vectorised overlap system), still
# minutes after it. It runs in the benchmark instead (python bench/extremes.py -> docs/extremes.md).
_SLOW = {("m=1e-2 (dense)", "3d")}


def _cases():
    for corner in CORNERS:
        for model in MODELS:
            marks = [pytest.mark.slow] if (corner, model) in _SLOW else []
            yield pytest.param(corner, model, marks=marks, id=f"{corner}-{model}")


@pytest.mark.parametrize(("corner", "model"), list(_cases()))
def test_corner(corner, model):
    outcome = run_corner(corner, model)  # ordering and conservation are asserted inside
    assert outcome.status == EXPECTED.get((corner, model), "ok"), outcome.detail
    if outcome.status != "ok" or model == "3d":
        # the 3D count is a sample: its bound is the sampled thresholds below g_max, not n_hi
        return
    bound = density_upper_bound(CORNERS[corner]())
    # physical bound (theory/density.py): at most min(m, m (g_max - P_cav_min)/eta) droplets per
    # volume can cavitate -- only droplets whose threshold the quench reaches; the reduced model
    # obeys it by construction of its thresholds, the theory by its root search (1e-12: root tolerance)
    assert 0 < outcome.n <= bound * (1 + 1e-12), (outcome.n, bound)


def test_check_ordering_refuses_a_density_above_the_models_bound():
    from elastocav.app.extremes import check_ordering
    from elastocav.parameters import Parameters

    p = Parameters()
    bound = density_upper_bound(p)  # 1.43e-4 < m = 1.875e-4 on the Fig. 2 set
    check_ordering(p, bound, upper=bound)
    with pytest.raises(AssertionError, match="upper bound"):
        check_ordering(p, 1.01 * bound, upper=bound)  # below m, above the bound
    with pytest.raises(AssertionError):
        check_ordering(p, 1.01 * p.m)  # default bound: m
