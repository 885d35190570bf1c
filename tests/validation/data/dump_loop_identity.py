"""Write the arrays and step diagnostics of a scene file's results to an ``.npz`` file.

    python dump_loop_identity.py SCENES.py OUT.npz

SCENES.py is a file with ``SCENES`` (names) and ``_scene(name)`` (a ``SimulationResult``): the
current tests/validation/test_loop_identity.py, or its first version (git show
87221ba:tests/validation/test_loop_identity.py) run by the 5ce469a checkout's python for the
reference. Same format for both, so two dumps compare array by array (np.array_equal = bit for bit).
"""

import runpy
import sys

import numpy as np

ARRAYS = ("radii", "times", "cavitation_times", "fields", "nucleation_times")
DIAGNOSTICS = ("steps", "dt_min", "dt_max", "material_final")


def main(scenes_file: str, out: str) -> None:
    scenes = runpy.run_path(scenes_file)
    data = {}
    for name in scenes["SCENES"]:
        if name == "fast_point":  # dropped: the fast integrator refuses the point coupling
            continue
        res = scenes["_scene"](name)
        for key in ARRAYS:
            data[f"{name}/{key}"] = np.asarray(getattr(res, key), dtype=float)
        for key in DIAGNOSTICS:
            data[f"{name}/{key}"] = np.asarray(res.diagnostics[key], dtype=float)
        data[f"{name}/stop_reason"] = np.asarray(res.diagnostics["stop_reason"])
    np.savez_compressed(out, **data)


if __name__ == "__main__":
    main(*sys.argv[1:])
