"""The shipped 3D reference ensemble (elastocav/data/reference_ensemble.json, written by
``python bench/reference_ensemble.py``): its design, split, statistics and provenance."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from elastocav.ensemble import load_reference_ensemble
from elastocav.parameters import Parameters

ROOT = Path(__file__).resolve().parents[1]
#: The split as published on the notice board at 20:18 UTC 2026-12-15, before any model was fitted;
#: pinned here so that it cannot move silently.
TEST_POINTS = {
    "br02",
    "br05",
    "br08",
    "br11",
    "br14",
    "br17",
    "br20",
    "br23",
    "nh_stiff_sparse_slow",
    "multi_fast_slow",
}
#: Batch 2: every point is a test point; frozen in bench/reference_ensemble_design.json (commit
#: 9e17aa4, BOARD 22:42 UTC 2026-12-17) before any of its runs and before any model change.
TEST_POINTS_BATCH2 = {
    "br24",
    "br25",
    "br27",
    "br28",
    "br30",
    "br31",
    "br32",
    "br33",
    "br39",
    "br42",
}
#: Batch 5: fresh test points, frozen in the design file (commit a4acd28's rule, 2026-12-22
#: 16:29 UTC) before any of their runs; no model was fitted to them or chosen while they were seen.
TEST_POINTS_BATCH5 = {
    "br34",
    "br35",
    "br36",
    "br37",
    "br38",
    "br40",
    "br41",
    "br43",
    "br44",
    "br47",
}
#: Batch 7: fresh test points again (rule frozen at commit eb00499, 18:15 UTC, before any of their
#: runs, after the candidate correction bench/cell_burst_candidate.py had been committed).
TEST_POINTS_BATCH7 = {
    "br45",
    "br46",
    "br48",
    "br49",
    "br50",
    "br51",
    "br54",
    "br57",
    "br58",
    "br61",
}
ALL_TEST_POINTS = TEST_POINTS | TEST_POINTS_BATCH2 | TEST_POINTS_BATCH5 | TEST_POINTS_BATCH7


@pytest.fixture(scope="module")
def ensemble():
    return load_reference_ensemble()


def _bench():
    path = ROOT / "bench" / "reference_ensemble.py"
    spec = importlib.util.spec_from_file_location("bench_reference_ensemble", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_design_has_the_points_the_issue_asks_for(ensemble):
    kinds = [p.kind for p in ensemble]
    assert kinds.count("breakage") >= 24
    assert kinds.count("neo_hookean") >= 3
    assert kinds.count("multi_rate") >= 3
    assert all(p.params.rate_changes for p in ensemble.select(kind="multi_rate"))
    assert {p.id for p in ensemble.select(split="test")} == ALL_TEST_POINTS
    assert all(p.split == ("test" if p.index % 3 == 2 else "fit") for p in ensemble.select(batch=1))
    assert {p.id for p in ensemble.select(batch=2)} == TEST_POINTS_BATCH2
    # the Breakage design spans the issue's ranges: alpha 1e-6..1e-4, E 30 kPa..1 MPa,
    # eta/m 1e4..1e6 E um^3, R_cav 0.5..3 um, D 5..200 um^2/s; half the points with independent
    # pressures (P_cav_min != E)
    breakage = ensemble.select(kind="breakage", batch=1)
    for name, lo, hi in (("alpha", 1e-6, 1e-4), ("E", 30e3, 1e6), ("R_cav", 0.5, 3), ("D", 5, 200)):
        values = [getattr(p.params, name) for p in breakage]
        assert lo <= min(values) and max(values) <= hi
        assert math.log(max(values) / min(values)) > 0.7 * math.log(hi / lo), name
    ratios = [p.params.eta_over_m / p.params.E for p in breakage]
    assert 1e4 <= min(ratios) and max(ratios) <= 1e6
    independent = [p for p in breakage if p.params.P_cav_min != pytest.approx(p.params.E)]
    assert len(independent) == len(breakage) // 2
    assert all(p.params.P_inf < p.params.P_cav_min for p in breakage)


def test_the_file_is_the_frozen_design_of_the_bench_script(ensemble):
    """The points are those of bench/reference_ensemble_design.json, and its Breakage points are
    today's scipy Sobol draw of bench/reference_ensemble.py (same seed, same ranges)."""
    frozen = json.loads((ROOT / "bench" / "reference_ensemble_design.json").read_text())["points"]
    assert [p.id for p in ensemble] == [f["id"] for f in frozen]
    assert [p.batch for p in ensemble] == [f.get("batch", 1) for f in frozen]
    for point, f in zip(ensemble, frozen, strict=True):
        assert point.params == Parameters.from_dict(f["params"])
        assert point.record["settings"]["box"] == f["settings"]["box"]
    bench = _bench()
    for row, f in enumerate(frozen[: bench.N_BREAKAGE]):
        assert f["sobol_row"] == row  # no design point was skipped
    sobol = bench.qmc.Sobol(d=len(bench.RANGES), scramble=True, seed=bench.SOBOL_SEED).random(64)
    for i, f in enumerate(frozen[: bench.N_BREAKAGE]):
        params = bench._breakage_point(bench._scale(sobol[f["sobol_row"]]), i % 2 == 1)
        assert params == Parameters.from_dict(f["params"])


def test_every_point_has_its_statistics_and_provenance(ensemble):
    meta = ensemble.meta
    assert meta["generated_by"].startswith("python bench/reference_ensemble.py")
    assert meta["package_version"] and len(meta["git_commit"]) == 40
    for p in ensemble:
        r, s = p.record["result"], p.record["settings"]
        runs = p.record["runs"]
        assert r["seeds_done"] >= 1, p.id
        if r["seeds_done"] < 2:  # no scatter to measure: no standard error, flagged
            assert p.n_se is None and not r["n_se_below_5pc"] and not meta["complete"]
            continue
        assert len(runs) == r["seeds_done"] and {x["seed"] for x in runs} <= set(p.record["seeds"])
        for run in runs:
            assert run["stop_reason"] == "t_end" and run["conservation_error"] < 1e-10
            assert run["wall_time"] > 0 and run["steps"] > 0
        assert s["box"] > 0 and s["grid_spacing"] > 0 and s["config"]["dt_max"] > 0
        # n is the pooled count over the seeds' boxes; the SE is the seed scatter but not below
        # the Poisson 1/sqrt(N), and the 5 % flag says which
        volume = s["box"] ** 3
        assert p.n == pytest.approx(sum(r["cavitated_counts"]) / (len(runs) * volume), rel=1e-12)
        assert r["n_se_poisson"] == pytest.approx(1 / math.sqrt(sum(r["cavitated_counts"])))
        assert p.n_se is not None and p.n_se >= r["n_se_poisson"] - 1e-15
        assert r["n_se_below_5pc"] == (p.n_se < 0.05)
        assert p.R_mean > p.params.R_cav and p.R_mean_se is not None
        # the fast models' predictions at the point are recorded (or why they failed)
        for model in ("si", "reduced"):
            assert "n" in p.predictions[model] or "error" in p.predictions[model]


def test_batch_two_breaks_the_tie_of_pressure_mode_and_eta_over_m(ensemble):
    """Batch 2 (fresh test points): its Sobol points are today's draw of design_batch2, and each
    combination of pressure mode and eta/m half occurs twice (batch 1 tied them: every scaled
    point below 1e5 E, every independent one above); the gap points have independent pressures at
    the pressure corner of largest gap."""
    bench = _bench()
    batch = ensemble.select(batch=2)
    assert all(p.kind == "breakage" and p.split == "test" for p in batch)
    assert len({p.index for p in ensemble}) == len(ensemble)
    combos = {}
    for p in batch:
        if p.record["role"].startswith("gap point"):
            assert p.record["pressures"] == "independent"
            assert p.params.P_cav_min == pytest.approx(2 * p.params.E)
            assert p.params.P_inf == pytest.approx(0.5 * p.params.P_cav_min)
            continue
        half = "low" if p.params.eta_over_m / p.params.E < bench.ETA_SPLIT else "high"
        key = (p.record["pressures"], half)
        combos[key] = combos.get(key, 0) + 1
    assert combos == {(m, h): 2 for m in ("scaled", "independent") for h in ("low", "high")}
    sobol = bench.qmc.Sobol(d=len(bench.RANGES), scramble=True, seed=bench.SOBOL_SEED).random(64)
    for p in batch:
        u = np.asarray(p.record.get("unit_cube") or sobol[p.record["sobol_row"]])
        params = bench._breakage_point(bench._scale(u), p.record["pressures"] == "independent")
        assert params == p.params, p.id
        assert np.allclose(u[:6], sobol[p.record["sobol_row"]][:6])


def test_batch_three_seeds_follow_the_frozen_rule():
    """Batch 3 (more seeds for the thin test points, frozen at commit a3e5750 before any of its
    runs): each test point's seed count is the rule of ``MORE_SEEDS_RULE`` applied to the recorded
    inputs (the shipped four seeds' cavitated droplets and wall time per seed) -- never a model's
    error -- and fit points keep their four seeds."""
    bench = _bench()
    frozen = json.loads((ROOT / "bench" / "reference_ensemble_design.json").read_text())
    batch3 = next(b for b in frozen["batches"] if b["batch"] == 3)
    assert set(batch3["seeds_total"]) == TEST_POINTS | TEST_POINTS_BATCH2
    for point in frozen["points"]:
        k = point.get("seeds_total")
        if point.get("batch", 1) >= 5:  # their own rules (test_fresh_batches_...)
            continue
        if point["split"] != "test":
            assert k is None, point["id"]
            continue
        inputs = batch3["inputs"][point["id"]]
        want = max(bench.SEEDS, math.ceil(bench.SEEDS / bench.MORE_SEEDS_SE**2 / inputs["N4"]))
        want = min(want, bench.SEEDS + math.floor(bench.MORE_SEEDS_CAP / inputs["wall_per_seed_s"]))
        assert k == batch3["seeds_total"][point["id"]] == want, point["id"]
        assert bench.seeds_of(point) == [1000 * point["index"] + j for j in range(1, k + 1)]


@pytest.mark.parametrize("number", [5, 7])
def test_fresh_batches_follow_their_frozen_rule(ensemble, number):
    """Batches 5 and 7 (fresh test points, each frozen before any of its runs): unused Sobol rows
    with the pressure mode balanced in each eta/m half, gap points at the corner of largest gap
    (one per half in batch 5, two in batch 7), each point's seed count re-derived from its frozen
    settings by the rule's arithmetic (never a model's error), and periodic runs with batch 4's
    solver (the drift term pinned)."""
    bench = _bench()
    frozen = json.loads((ROOT / "bench" / "reference_ensemble_design.json").read_text())
    rule = next(b for b in frozen["batches"] if b["batch"] == number)
    rows, spare, gaps, ids = {
        5: (bench.BATCH5_ROWS, bench.BATCH5_SPARE_ROWS, 1, TEST_POINTS_BATCH5),
        7: (bench.BATCH7_ROWS, bench.BATCH7_SPARE_ROWS, 2, TEST_POINTS_BATCH7),
    }[number]
    assert rule["rule"] == {5: bench.BATCH5_RULE, 7: bench.BATCH7_RULE}[number]
    batch = ensemble.select(batch=number)
    assert {p.id for p in batch} == ids == set(rule["seeds_total"])
    sobol = bench.qmc.Sobol(d=len(bench.RANGES), scramble=True, seed=bench.SOBOL_SEED).random(64)
    combos, gap_halves = {}, []
    for p in batch:
        assert p.kind == "breakage" and p.split == "test"
        row, u = p.record["sobol_row"], np.asarray(p.record["unit_cube"])
        params = bench._breakage_point(bench._scale(u), p.record["pressures"] == "independent")
        assert params == p.params, p.id
        assert np.allclose(u[:6], sobol[row][:6])
        half = "low" if p.params.eta_over_m / p.params.E < bench.ETA_SPLIT else "high"
        if p.record["role"].startswith("gap point"):
            assert row in spare and p.record["gap_ratio_absorber"] >= 2
            assert p.params.P_cav_min == pytest.approx(2 * p.params.E)
            assert p.params.P_inf == pytest.approx(0.5 * p.params.P_cav_min)
            gap_halves.append(half)
            continue
        assert row in rows and np.array_equal(u, sobol[row])
        key = (p.record["pressures"], half)
        combos[key] = combos.get(key, 0) + 1
        s = p.record["settings"]
        per_seed = bench.estimated_cost(p.params, s, s["droplets_per_seed"])
        want = max(bench.SEEDS, math.ceil(bench.SEEDS * 400 / s["planned_droplets"]))
        want = max(bench.SEEDS, min(want, math.floor(bench.BATCH5_COST_CAP / per_seed)))
        assert rule["seeds_total"][p.id] == want, p.id
        assert p.record["seeds"][:want] == [1000 * p.index + j for j in range(1, want + 1)]
        assert s["config"]["equilibrium_drift"] == "c_sat" and s["config"]["far_field_correction"]
        assert all(r["periodic"] for r in p.record["runs"]), p.id
    assert sum(combos.values()) == len(rows)
    for h in ("low", "high"):  # the modes split evenly (to one) within each half
        counts = [combos.get((m, h), 0) for m in ("scaled", "independent")]
        assert abs(counts[0] - counts[1]) <= 1, (h, combos)
    assert sorted(gap_halves) == ["high"] * gaps + ["low"] * gaps


def test_batch_six_seeds_follow_the_frozen_rule(ensemble):
    """Batch 6 (more seeds for every point, frozen before any of its runs): each point's seed
    count is BATCH6_RULE applied to the recorded inputs (its seeds and standard error of n in the
    file before, its wall time per seed) -- never a model's error; a merged point holds exactly
    those seeds, consecutive, and its statistics are over all of them (the file says which points
    were merged)."""
    bench = _bench()
    frozen = json.loads((ROOT / "bench" / "reference_ensemble_design.json").read_text())
    rule = next(b for b in frozen["batches"] if b["batch"] == 6)
    assert rule["rule"] == bench.BATCH6_RULE
    meta = next(b for b in ensemble.meta["batches"] if b["batch"] == 6)
    for p in (p for p in ensemble if p.batch != 7):  # batch 7 came after batch 6
        inputs, k6 = rule["inputs"][p.id], rule["seeds_total"][p.id]
        k, se = inputs["K"], inputs["se"]
        want = max(k, math.ceil(k * (se / bench.BATCH6_SE) ** 2))
        want = min(want, k + math.floor(bench.BATCH6_CAP / inputs["wall_per_seed_s"]))
        assert k6 == want, p.id
        seeds = [r["seed"] for r in p.record["runs"]]
        if p.id in meta["merged"]:
            assert seeds == [1000 * p.index + j for j in range(1, k6 + 1)], p.id
            assert p.record["result"]["seeds_done"] == k6 and p.complete
        else:
            assert len(seeds) == k, p.id
    assert set(meta["merged"]) | set(meta["not_merged"]) == {
        p.id
        for p in ensemble
        if p.batch != 7 and rule["seeds_total"][p.id] > rule["inputs"][p.id]["K"]
    }


def test_every_run_says_which_solver_made_it(ensemble):
    """Batch 3 reran the points with the far-field correction of the sphere coupling; each run
    record says whether it had it and the commit it ran with, and each point counts both kinds
    (so a file mixing solvers cannot pass for one solver's answer)."""
    for p in ensemble:
        runs = p.record["runs"]
        flags = [run["far_field_correction"] for run in runs]
        assert all(isinstance(f, bool) for f in flags), p.id
        assert all(len(run["git_commit"]) == 40 for run in runs), p.id
        assert p.record["runs_solver"] == {
            "far_field_correction": sum(flags),
            "kernel_average_read": len(flags) - sum(flags),
        }
        if p.split == "test":  # batch 3's first phase reran every test point
            assert all(flags), p.id


def test_a_point_is_found_by_its_id_and_a_wrong_id_is_named(ensemble):
    assert ensemble.point("br42").id == "br42"
    with pytest.raises(KeyError, match="point_id='br99'"):
        ensemble.point("br99")


def test_batch_four_references_are_periodic_boxes_of_batch_three_droplets(ensemble):
    """Batch 4 (frozen at commit d2b343b before any of its runs): every point's references are
    periodic boxes with batch 3's seeds, boxes, h and solver -- the same droplets, since a seed
    and a box fix them -- and batch 3's no-flux runs stay beside them, so that the wall effect of
    each point is a paired difference the file's numbers reproduce."""
    bench = _bench()
    assert ensemble.meta["boundaries"] == "periodic"
    frozen = json.loads((ROOT / "bench" / "reference_ensemble_design.json").read_text())
    assert next(b for b in frozen["batches"] if b["batch"] == 4)["rule"] == bench.PERIODIC_RULE
    for p in (p for p in ensemble if p.batch < 5):  # batch 5 ran periodic only
        runs, no_flux = p.record["runs"], p.record["no_flux"]["runs"]
        assert p.record["boundaries"] == "periodic"
        assert all(r["periodic"] and r["far_field_correction"] for r in runs), p.id
        assert [r["seed"] for r in runs] == p.record["seeds"]
        paired = runs[: len(no_flux)]  # batch 6's extra seeds have no no-flux twin
        assert [r["seed"] for r in paired] == [r["seed"] for r in no_flux]
        for r, q in zip(paired, no_flux, strict=True):
            assert r["nucleated"] == q["nucleated"], (p.id, r["seed"])  # the same droplets
        counts = sum(r["count"] for r in paired), sum(q["count"] for q in no_flux)
        assert sum(r["count"] for r in runs) == p.record["result"]["cavitated_total"]
        assert counts[1] == p.record["no_flux"]["result"]["cavitated_total"]
        assert p.record["wall_effect"]["n"] == pytest.approx(counts[1] / counts[0] - 1, abs=1e-12)


def test_box_size_check_doubles_the_side_at_its_frozen_points(ensemble):
    """The box-size check of batch 4: the first seeds of its points in a periodic box of twice
    the side (8x the volume), its difference to the point's reference recomputed from both."""
    bench = _bench()
    checks = ensemble.meta["box_check"]
    assert set(checks) == set(bench.BOX_CHECK_POINTS)
    for pid, check in checks.items():
        point = ensemble.point(pid)
        assert check["box"] == pytest.approx(2 * point.record["settings"]["box"])
        assert check["seeds"] == point.record["seeds"][: bench.BOX_CHECK_SEEDS]
        assert [r["seed"] for r in check["runs"]] == check["seeds"]
        assert all(r["periodic"] and r["stop_reason"] == "t_end" for r in check["runs"])
        count = sum(r["count"] for r in check["runs"])
        n = count / (len(check["runs"]) * check["box"] ** 3)
        assert check["result"]["n"] == pytest.approx(n, rel=1e-12)
        assert check["vs_ensemble_box"]["n"] == pytest.approx(n / point.n - 1, rel=1e-9)


def test_rerun_settings_repeat_the_shipped_runs():
    """A rerun of a point (bench/more_seeds.py, bench/grid_check.py) takes its box, grid and
    solver config, pins the drift term of the batches' time (c_sat, which the stored config does
    not name) and the file's periodic boundaries; a grid spacing can be changed alone."""
    ensemble = load_reference_ensemble()
    meta = json.loads((ROOT / "elastocav" / "data" / "reference_ensemble.json").read_text())
    assert meta["boundaries"] == "periodic"
    point = ensemble.point("br17")
    s = point.record["settings"]
    assert "equilibrium_drift" not in s["config"]
    kwargs = point.rerun_settings()
    assert kwargs == {
        "box": s["box"],
        "grid_spacing": s["grid_spacing"],
        "config": {**s["config"], "equilibrium_drift": "c_sat"},
        "periodic": True,
    }
    assert point.rerun_settings(1.25)["grid_spacing"] == 1.25
