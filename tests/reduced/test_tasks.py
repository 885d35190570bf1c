"""The sweep task of the reduced model."""

import json

import pytest

from elastocav import get_preset
from elastocav.reduced import InnerBoundary, solve_density_dynamic
from elastocav.reduced.tasks import density_dynamic, generations


def test_sweep_task_returns_json_with_the_same_density():
    params = get_preset("fig3_breakage")
    result = density_dynamic(params, None, n_cells=12, rtol=1e-2, inner="fixed")
    json.dumps(result)
    # the task is a thin wrapper: identical arithmetic, identical root
    fixed = InnerBoundary.FIXED_AT_R_CAV
    assert result["n"] == solve_density_dynamic(params, n_cells=12, rtol=1e-2, inner=fixed)
    assert result["inner"] == "fixed" and result["n_cells"] == 12


def test_sweep_task_names_a_bad_mode():
    with pytest.raises(ValueError, match="inner="):
        density_dynamic(get_preset("fig3_breakage"), None, inner="sideways")


def test_generations_task_is_json_and_names_a_bad_rule():
    params = get_preset("fig3_breakage")
    result = generations(params, None, n_cells=8, rtol=3e-2, sharing="volume")
    json.dumps(result)
    assert result["n_generations"] == 1 and result["sharing"] == "volume"
    with pytest.raises(ValueError, match="sharing="):
        generations(params, None, sharing="evenly")
