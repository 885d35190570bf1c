"""
A parameter sweep on a local dask cluster
=========================================

:func:`elastocav.app.sweep.run_sweep` runs many jobs -- a task, parameters, a seed -- on local
processes or on a dask.distributed cluster with the same code, and caches every finished job on
disk, so an interrupted sweep resumes where it stopped. Here: a ``LocalCluster`` of two workers and
the SI theory's density over a grid of rates and mesh heterogeneities (tiny jobs).
On a real cluster, start ``dask scheduler`` and ``dask worker tcp://HEAD:8786`` and pass that
address instead.
"""

# %%
import tempfile

import numpy as np
from distributed import LocalCluster

from elastocav import Parameters
from elastocav.app.sweep import Job, run_sweep

base = Parameters()
rates = np.geomspace(5e-6, 1e-4, 4)
heterogeneities = np.array([1e4, 1e5, 1e6]) * base.E  # eta/m in Pa um^3
jobs = [
    Job("elastocav.theory.tasks:density", base.replace(alpha=a, eta_over_m=h))
    for a in rates
    for h in heterogeneities
]

cache = tempfile.mkdtemp()
with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
    outcomes = run_sweep(jobs, cache_dir=cache, scheduler=cluster.scheduler_address, progress=False)

# %%
# Outcomes come back in input order, each with ``ok``, ``result`` (the task's dict) or ``error``.
n = np.array([o.result["n"] for o in outcomes]).reshape(len(rates), len(heterogeneities))
print("n [1/um^3]; rows alpha [1/(s nu)], columns eta/m [E um^3]")
print("alpha \\ eta/m " + "".join(f"{h / base.E:>10.0e}" for h in heterogeneities))
for a, row in zip(rates, n, strict=True):
    print(f"{a:13.2e} " + "".join(f"{v:10.3e}" for v in row))

# %%
# A second call finds every job in the cache and computes nothing (no cluster needed).
again = run_sweep(jobs, cache_dir=cache, progress=False)
print("from cache:", sum(o.cached for o in again), "of", len(again))
