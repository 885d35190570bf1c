"""SI nucleation figure in quick mode: the SI's statement holds and material is conserved."""

import json


def test_quick(quick_figure):
    tmp_path = quick_figure("si_nucleation").out
    meta = json.loads((tmp_path / "si_nucleation.json").read_text())
    nh, br = meta["Neo-Hookean"], meta["Breakage"]
    assert nh["nucleated"] > 20 and br["nucleated"] > 20  # 0.1 1/s over ~850 s: about 85 events
    # SI: most new droplets grow with NH, most stay at mesh size with BR ("most": > 3/4; the same
    # scene in tests/validation/test_nucleation.py measured 98 % and 90 %)
    assert nh["grew_past_5_ell"] > 0.75 * nh["nucleated"]
    assert br["grew_past_5_ell"] < 0.25 * br["nucleated"]
    assert max(nh["conservation_error"], br["conservation_error"]) < 1e-10
