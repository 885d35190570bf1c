"""The extremes matrix: every model on every corner gives an ordered result or a documented outcome."""

import pytest

from elastocav.app.extremes import CORNERS, MODELS, run_corner

# documented outcomes other than "ok" (docs/extremes.md): a 10 MPa matrix never cavitates
# (P_cav_min above the largest driving of the quench); a quench of 1.6e6 s does not fit the 3D
# step budget of the matrix
EXPECTED = {
    ("E=10 MPa", "theory"): "no-cavitation",
    ("E=10 MPa", "reduced"): "no-cavitation",
    ("alpha=1e-8 (slow, long)", "3d"): "budget",
}


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("corner", list(CORNERS))
def test_corner(corner, model):
    outcome = run_corner(corner, model)  # ordering and conservation are asserted inside
    assert outcome.status == EXPECTED.get((corner, model), "ok"), outcome.detail
