"""Where the scene runner picks the cell model for the density and the final radius (issue 11).

Issue 11 asks the reduced cell model for "a faster path (<= 50 ms per density) if it stays in the
runner's menu". The runner (:func:`elastocav.app.runner.choose_model`) picks by the error map
(:mod:`elastocav.app.error_map`): the cheapest model whose expected error ``|e| + uncertainty``
meets the accuracy, else the most accurate one. This script asks it, for scenes that want the
density and the final radius (the observables the theory delivers too), at many parameter sets
and accuracies, which model it picks:

* ``breakage``: Sobol points of the ensemble's Breakage design (its ranges and its two pressure
  modes, ``bench/reference_ensemble.py``; a fresh scrambled sequence, seed :data:`SEED`, not the
  design's points), the infeasible ones (no cavitation, or the SI radius below 1.5 R_cav) left out
  as in the design;
* ``multi_rate``, ``neo_hookean``: the ensemble's hand-picked points of these groups (the map's
  range there is their own), and the paper's presets of these groups.

For each scene it also records the expected worst error (over n and R) of the absorber theory and
of the cell model at the mapped setting (24 cells, rtol 1e-3; the other settings only add the
table's difference to it). The same scenes asking for the polydispersity std R/<R> (no box: the
density models that predict it, ``absorber``'s constant, ``free_growth`` and ``cell``; the SI
theory and the cell model without uptake predict none) give the second table, with the expected
error of each. No
model runs: this is the runner's choice, not a measurement.

    python bench/runner_menu.py [--points 256] [--write]

``--write`` writes ``bench/runner_menu.md`` (atomically) besides printing it.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import sys
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from elastocav import get_preset
from elastocav.app.error_map import default_error_map, group_of, predicts
from elastocav.app.runner import (
    _MAPPED_REDUCED_SETTING,
    Model,
    TradeoffTable,
    _worst_error,
    choose_model,
)
from elastocav.app.scene import Observable, parse_scene
from elastocav.storage import git_commit, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
import reference_ensemble  # noqa: E402  (the design's ranges and point construction)

SEED = 20261218
ACCURACIES = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)
OBSERVABLES = (Observable.DENSITY, Observable.FINAL_RADIUS)
#: The second table's scenes ask for this alone.
POLYDISPERSITY = (Observable.POLYDISPERSITY,)
PRESETS = ("fig2_breakage", "fig3_breakage", "fig2_neo_hookean", "fig5_double_quench")


def breakage_scenes(count: int) -> list[tuple[str, object]]:
    sobol = qmc.Sobol(d=len(reference_ensemble.RANGES), scramble=True, seed=SEED).random(count)
    out = []
    for i, u in enumerate(sobol):
        params = reference_ensemble._breakage_point(reference_ensemble._scale(u), i % 2 == 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if reference_ensemble._infeasible(params) is None:
                out.append((f"sobol{i}", params))
    return out


def label(choice) -> str:
    if choice.model is Model.THEORY:
        return f"theory:{choice.setting.get('density_model', 'si')}"
    return choice.model.value


def count_picks(picks, group, name, params, base, table, error_map) -> None:
    """Add the model ``choose_model`` picks for the scene ``base`` at ``params``, at every
    accuracy of :data:`ACCURACIES`, to ``picks[(group, accuracy)]`` (and "none meets")."""
    for accuracy in ACCURACIES:
        scene = dataclasses.replace(base, name=name, params=params, accuracy=accuracy)
        choice = choose_model(scene, table, error_map=error_map)
        counter = picks.setdefault((group, accuracy), Counter())
        counter[label(choice)] += 1
        counter["none meets"] += not choice.meets_target
        if choice.model is Model.REDUCED and choice.meets_target:
            counter["reduced, meeting it"] += 1


def pick_table(picks, counts, models) -> list[str]:
    """Markdown rows: per group and accuracy, how often each of ``models`` was picked."""
    lines = [
        "| group | scenes | accuracy | " + " | ".join(models) + " |",
        "|---|---|---|" + "---|" * len(models),
    ]
    for (group, accuracy), counter in picks.items():
        lines.append(
            f"| {group} | {counts[group]} | {accuracy:.0%} | "
            + " | ".join(str(counter.get(m, 0)) for m in models)
            + " |"
        )
    return lines


def polydispersity_section(scenes, table, error_map) -> list[str]:
    """Markdown lines: the runner's picks for scenes asking for the polydispersity (no box), and
    the expected error |e| + uncertainty of each density model that predicts it."""
    theory = {
        r["setting"]["density_model"]: r
        for r in table.settings(Model.THEORY)
        if predicts(f"theory:{r['setting'].get('density_model')}", "polydispersity")
    }
    base = parse_scene({"observables": [o.value for o in POLYDISPERSITY]})
    picks: dict[tuple[str, float], Counter] = {}
    expected: dict[str, dict[str, list[float]]] = {}
    counts = Counter()
    for name, params in scenes:
        group = group_of(params)
        counts[group] += 1
        for model, row in theory.items():
            value = _worst_error(
                row, POLYDISPERSITY, None, params=params, error_map=error_map, table=table
            )
            expected.setdefault(group, {}).setdefault(model, []).append(value)
        count_picks(picks, group, name, params, base, table, error_map)
    models = [*sorted({m for c in picks.values() for m in c} - {"none meets"}), "none meets"]
    lines = [
        "",
        "## Scenes asking for the polydispersity",
        "",
        "The same scenes asking for the polydispersity std R/<R> alone, no 3D box. Candidates: "
        "the density models that predict it (`absorber`: its constant 0.076; `free_growth` and "
        "`cell`: Eqs. [A5e]-[A5p], each at its own n); the SI theory and the cell model without "
        "uptake (`reduced`) predict none and are never picked. Counts of the model "
        "`choose_model` picks:",
        "",
        *pick_table(picks, counts, models),
    ]
    lines += [
        "",
        "Expected error of the polydispersity (|e| + uncertainty of the error map), per scene, "
        "min / median / max:",
        "",
        "| group | scenes | " + " | ".join(f"theory:{m}" for m in theory) + " |",
        "|---|---|" + "---|" * len(theory),
    ]
    for group, values in expected.items():
        cells = [
            f"{min(v):.1%} / {np.median(v):.1%} / {max(v):.1%}" for v in (values[m] for m in theory)
        ]
        lines.append(f"| {group} | {counts[group]} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=256, help="Sobol points (power of 2)")
    parser.add_argument("--write", action="store_true", help="write bench/runner_menu.md")
    args = parser.parse_args(argv)

    table, error_map = TradeoffTable.load(), default_error_map()
    rows = {
        "theory:absorber": next(
            r
            for r in table.settings(Model.THEORY)
            if r["setting"].get("density_model") == "absorber"
        ),
        "reduced": next(
            r for r in table.settings(Model.REDUCED) if r["setting"] == _MAPPED_REDUCED_SETTING
        ),
    }
    scenes = breakage_scenes(args.points)
    scenes += [(p.id, p.params) for p in error_map.ensemble if group_of(p.params) != "breakage"]
    scenes += [(name, get_preset(name)) for name in PRESETS]
    base = parse_scene({"observables": [o.value for o in OBSERVABLES]})

    picks: dict[tuple[str, float], Counter] = {}
    margins: dict[str, list[float]] = {}
    reduced_better: dict[str, list[str]] = {}
    counts = Counter()
    for name, params in scenes:
        group = group_of(params)
        counts[group] += 1
        worst = {
            key: _worst_error(
                row, OBSERVABLES, None, params=params, error_map=error_map, table=table
            )
            for key, row in rows.items()
        }
        margins.setdefault(group, []).append(worst["reduced"] - worst["theory:absorber"])
        if worst["reduced"] < worst["theory:absorber"]:
            reduced_better.setdefault(group, []).append(name)
        count_picks(picks, group, name, params, base, table, error_map)

    extra = ["none meets", "reduced, meeting it"]
    models = [*sorted({m for c in picks.values() for m in c} - set(extra)), *extra]
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Where the runner picks the cell model for n and R",
        "",
        f"`python bench/runner_menu.py --points {args.points}`, {now}, commit "
        f"`{git_commit(ROOT)[:10]}`; ensemble {error_map.source} ({len(error_map.ensemble)} points). "
        "Scenes asking for density and final_radius, no 3D box (so the 3D solver is no candidate: "
        "the fast models only). Counts of the model `choose_model` picks; `none meets`: of these "
        "choices, those where no model meets the accuracy (the most accurate one is picked); "
        "`reduced, meeting it`: the cell model (no uptake) picked and meeting the accuracy:",
        "",
        *pick_table(picks, counts, models),
    ]
    lines += [
        "",
        "Expected worst error (|e| + uncertainty, max over n and R) of the cell model (24 cells) "
        "minus that of the absorber theory, per scene:",
        "",
        "| group | scenes | min | median | max | scenes where the cell model is more accurate |",
        "|---|---|---|---|---|---|",
    ]
    for group, values in margins.items():
        finite = [v for v in values if math.isfinite(v)]
        better = reduced_better.get(group, [])
        lines.append(
            f"| {group} | {len(values)} | {min(finite):+.1%} | {np.median(finite):+.1%} | "
            f"{max(finite):+.1%} | {len(better)}"
            + (f" ({', '.join(better[:8])}{', ...' if len(better) > 8 else ''})" if better else "")
            + " |"
        )
    lines += polydispersity_section(scenes, table, error_map)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        write_text_atomic(ROOT / "bench" / "runner_menu.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
