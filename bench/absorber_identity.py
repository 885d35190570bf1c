"""Reference values of the absorber model, stored before a change that must not move its answers.

Run: ``python bench/absorber_identity.py [--out FILE]`` (default
``tests/theory/data/absorber_identity.json``). It records, with the git commit of the code that
computed them, every preset's :func:`~elastocav.theory.absorber.predict_density_absorber` fields
and generation densities, the kinetic cavitation time, the prediction at every point of the frozen
reference-ensemble design (``bench/reference_ensemble_design.json``, batches 1 and 2) and a small
vectorised sweep. ``tests/theory/test_absorber_identity.py`` compares today's code with them.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np

from elastocav.parameters import Parameters
from elastocav.presets import PRESETS
from elastocav.storage import git_commit, write_json_atomic
from elastocav.theory import NoCavitationError
from elastocav.theory.absorber import (
    generation_densities,
    kinetic_cavitation_time,
    predict_density_absorber,
    solve_density_absorber_many,
)

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "theory" / "data" / "absorber_identity.json"
DESIGN = ROOT / "bench" / "reference_ensemble_design.json"
#: The sweep: the Fig. 2 set over alpha x eta/m (eta/m in units of E um^3).
SWEEP_ALPHA = np.geomspace(1e-6, 1e-4, 5)
SWEEP_ETA_PER_E = np.geomspace(1e4, 1e6, 4)


def record(params: Parameters, phi: float | None = None) -> dict:
    """Everything the model answers at ``params`` (or why it does not); ``phi``: the absorbed
    fraction (default: the module's ABSORBED_FRACTION)."""
    phi = {} if phi is None else {"phi": phi}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            pred = predict_density_absorber(params, **phi)
        except (NoCavitationError, ValueError) as err:
            return {"error": f"{type(err).__name__}: {err}"}
        return {
            **pred.as_dict(),
            "generations": list(generation_densities(params, **phi)),
            "kinetic_cavitation_time": kinetic_cavitation_time(params),
        }


def sweep(phi: float | None = None) -> dict:
    base = Parameters()
    alpha, eta = np.meshgrid(SWEEP_ALPHA, SWEEP_ETA_PER_E * base.E, indexing="ij")
    phi = {} if phi is None else {"phi": phi}
    n = solve_density_absorber_many(base, alpha=alpha, eta_over_m=eta, **phi)
    return {"alpha": alpha.tolist(), "eta_over_m": eta.tolist(), "n": n.tolist()}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    commit = git_commit(ROOT)
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "theory"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    design = json.loads(DESIGN.read_text())["points"]
    data = {
        "generated_by": "python bench/absorber_identity.py",
        "git_commit": commit,
        "theory_modified_since_commit": bool(dirty),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "presets": {name: record(p) for name, p in PRESETS.items()},
        "design_points": {
            p["id"]: {"params": p["params"], **record(Parameters.from_dict(p["params"]))}
            for p in design
        },
        "sweep": sweep(),
    }
    write_json_atomic(args.out, data)
    print(f"wrote {args.out} ({len(data['presets'])} presets, {len(design)} design points)")


if __name__ == "__main__":
    main()
