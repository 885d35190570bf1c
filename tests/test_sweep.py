"""Sweeps: local processes and a real dask.distributed LocalCluster give the same cached results."""

import json

import pytest

from elastocav import Parameters
from elastocav.app.sweep import Job, ResultCache, run_sweep
from elastocav.theory import predict_density
from tests.extras import require

TASK = "elastocav.theory.tasks:density"


def _jobs(count=4):
    return [Job(TASK, Parameters(alpha=1e-5 * (1 + k))) for k in range(count)]


def test_local_sweep_matches_direct_calls_and_caches(tmp_path):
    jobs = _jobs()
    first = run_sweep(jobs, cache_dir=tmp_path, max_workers=2, progress=False)
    assert all(o.ok and not o.cached for o in first)
    for job, outcome in zip(jobs, first, strict=True):
        assert outcome.result["n"] == predict_density(job.params).n
    files = {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")}
    assert len(files) == len(jobs)
    again = run_sweep(jobs, cache_dir=tmp_path, max_workers=2, progress=False)
    assert all(o.cached for o in again)
    assert [o.result for o in again] == [o.result for o in first]
    assert {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")} == files  # nothing rewritten


def test_interrupted_sweep_resumes_to_identical_results(tmp_path):
    jobs = _jobs(6)
    reference = run_sweep(jobs, cache_dir=tmp_path / "whole", max_workers=2, progress=False)
    # a sweep killed after three jobs leaves exactly their cache files (written atomically)
    run_sweep(jobs[:3], cache_dir=tmp_path / "resumed", max_workers=2, progress=False)
    assert not list((tmp_path / "resumed").glob("*.tmp"))
    resumed = run_sweep(jobs, cache_dir=tmp_path / "resumed", max_workers=2, progress=False)
    assert [o.cached for o in resumed] == [True] * 3 + [False] * 3
    assert [o.result for o in resumed] == [o.result for o in reference]


def test_a_failing_job_is_reported_and_does_not_stop_the_others(tmp_path):
    bad = Job(TASK, Parameters().with_stiffness(1e7))  # no droplet cavitates: NoCavitationError
    outcomes = run_sweep([*_jobs(2), bad], cache_dir=tmp_path, max_workers=2, progress=False)
    assert [o.ok for o in outcomes] == [True, True, False]
    assert "NoCavitationError" in outcomes[2].error and "10000000" in outcomes[2].error
    assert ResultCache(tmp_path).get(bad.key()) is None  # failures are not cached


def test_dask_local_cluster_gives_the_same_results(tmp_path):
    distributed = require("distributed")
    jobs = _jobs(3)
    local = run_sweep(jobs, cache_dir=tmp_path / "local", max_workers=2, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = run_sweep(
            jobs, cache_dir=tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False
        )
    assert [o.result for o in remote] == [o.result for o in local]


def test_job_keys_depend_on_everything_that_matters():
    base = Job(TASK, Parameters(), seed=1)
    assert base.key() == Job(TASK, Parameters(), seed=1).key()
    assert base.key() != Job(TASK, Parameters(), seed=2).key()
    assert base.key() != Job(TASK, Parameters(alpha=2e-5), seed=1).key()
    assert (
        base.key() != Job(TASK, Parameters(), seed=1, options={"linear_distribution": True}).key()
    )
    json.dumps(base.description())
    with pytest.raises(ValueError, match="task"):
        Job("no_colon", Parameters())
    with pytest.raises(ValueError, match="seed"):
        Job(TASK, Parameters(), seed=-1)
