"""Sweeps: run many (task, parameters, seed) jobs, locally or on a dask.distributed cluster, with a cache.

Every job is a pure function of its task, parameters, seed and options. Its result -- a JSON-able
dict -- is stored under a key that hashes those together with the package version, written
atomically as soon as the job finishes. Re-running a sweep therefore recomputes nothing that
finished, and a sweep killed half-way resumes where it stopped with identical results.

Executors: by default local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`, no
set-up). Given a scheduler address the same jobs run on a ``dask.distributed`` cluster through its
``concurrent.futures`` interface (``Client.get_executor``)::

    dask scheduler --port 8786 &            # on the head node
    dask worker tcp://HEAD:8786 --nworkers 4 &   # on each worker node (or dask-jobqueue on SLURM)
    elastocav figures --scheduler tcp://HEAD:8786   # the figures' 3D ensembles on the cluster

or from Python, ``run_sweep(jobs, cache_dir="cache", scheduler="tcp://HEAD:8786")``.

A job that raises is reported with its parameters and does not stop the others.
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import importlib
import json
import os
import signal
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from elastocav import __version__
from elastocav.parameters import Parameters
from elastocav.progress import progress_bar
from elastocav.storage import dumps_json, to_json_compatible, write_text_atomic

__all__ = ["CONNECT_TIMEOUT", "Job", "JobOutcome", "ResultCache", "connect", "run_sweep"]


@dataclass(frozen=True)
class Job:
    """One unit of a sweep.

    Args:
        task: import path ``"module:function"`` of a function ``f(params, seed, **options) -> dict``.
        params: the physical parameters.
        seed: seed of every random choice of the job (None for deterministic tasks).
        options: further keyword arguments of the task (JSON-able values).
    """

    task: str
    params: Parameters
    seed: int | None = None
    options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if ":" not in self.task:
            raise ValueError(f"parameter task={self.task!r}: expected 'module:function'")
        if self.seed is not None and (not isinstance(self.seed, int) or self.seed < 0):
            raise ValueError(
                f"parameter seed={self.seed!r} outside the allowed range: None or an int >= 0"
            )

    def description(self) -> dict:
        """The JSON-able identity of the job (what its cache key hashes, without the version)."""
        return {
            "task": self.task,
            "params": self.params.to_dict(),
            "seed": self.seed,
            "options": self.options,
        }

    def key(self) -> str:
        """Cache key: SHA-256 of the job's identity and the package version."""
        text = dumps_json({**self.description(), "version": __version__}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class JobOutcome:
    """What came of one job: its result dict, or the error it raised."""

    job: Job
    result: dict | None
    error: str | None
    cached: bool

    @property
    def ok(self) -> bool:
        return self.error is None


class ResultCache:
    """Finished results as one JSON file per job key, written atomically."""

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)

    def _path(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def get(self, key: str) -> dict | None:
        path = self._path(key)
        if not path.exists():
            return None
        return json.loads(path.read_text())["result"]

    def put(self, job: Job, result: dict) -> None:
        payload = dumps_json({"job": job.description(), "result": result}, sort_keys=True)
        write_text_atomic(self._path(job.key()), payload)


def _run_job(job: Job) -> dict:
    """Execute one job (in a worker process or on a dask worker)."""
    module, name = job.task.split(":")
    function = getattr(importlib.import_module(module), name)
    result = function(job.params, job.seed, **job.options)
    if not isinstance(result, dict):
        raise TypeError(f"task {job.task} returned {type(result).__name__}, expected a dict")
    # standard JSON (NaN/inf -> null) here, so that a fresh result equals the cached one; fails
    # here, not in the cache, if the result is not JSON-able
    return to_json_compatible(result)


#: Seconds to wait for a dask scheduler before giving up (a wrong address fails fast).
CONNECT_TIMEOUT = 10.0


def connect(scheduler: str, timeout: float | None = None):
    """A ``distributed.Client`` of ``scheduler``; ConnectionError naming it if none answers within
    ``timeout`` seconds (default :data:`CONNECT_TIMEOUT`)."""
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise ValueError(
            f"parameter scheduler={scheduler!r}: allowed is a dask scheduler address such as "
            "tcp://host:8786"
        )
    try:
        from distributed import Client  # lazy: an optional extra (elastocav[sweep])
    except ImportError:
        raise ConnectionError(
            "a scheduler needs the optional dependency distributed: pip install 'elastocav[sweep]'"
        ) from None
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as err:
        raise ConnectionError(
            f"no dask scheduler answered at {scheduler} within {timeout:g} s ({type(err).__name__})"
        ) from None


def _ignore_sigint() -> None:
    """Worker processes leave Ctrl-C to the parent, which stops them (no traceback per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(executor) -> None:
    """Terminate the worker processes of a local pool at once (after Ctrl-C)."""
    for process in list(getattr(executor, "_processes", {}).values()):
        process.terminate()


def _executor(scheduler: str | None, max_workers: int | None):
    if scheduler is None:
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=max_workers, initializer=_ignore_sigint
        )
        return pool, None
    client = connect(scheduler)
    return client.get_executor(), client


def run_sweep(
    jobs: Sequence[Job] | Iterable[Job],
    *,
    cache_dir: str | os.PathLike,
    scheduler: str | None = None,
    max_workers: int | None = None,
    progress: bool = True,
) -> list[JobOutcome]:
    """Run ``jobs`` (skipping those already in the cache) and return their outcomes in input order.

    Args:
        jobs: the jobs; duplicates run once.
        cache_dir: folder of the result cache (created if missing).
        scheduler: address of a dask.distributed scheduler (``tcp://host:8786``); None: local processes.
        max_workers: local worker processes (default: os.cpu_count()); ignored with a scheduler.
        progress: show a tqdm progress bar over jobs.
    """
    jobs = list(jobs)
    cache = ResultCache(cache_dir)
    outcomes: dict[str, JobOutcome] = {}
    todo: dict[str, Job] = {}
    for job in jobs:
        key = job.key()
        if key in outcomes or key in todo:
            continue
        cached = cache.get(key)
        if cached is not None:
            outcomes[key] = JobOutcome(job, cached, None, cached=True)
        else:
            todo[key] = job
    bar = progress_bar(len(todo), description="sweep", unit="job", enabled=progress and bool(todo))
    if todo:
        executor, client = _executor(scheduler, max_workers)
        futures: dict = {}
        try:
            futures = {executor.submit(_run_job, job): key for key, job in todo.items()}
            for future in concurrent.futures.as_completed(futures):
                key = futures[future]
                job = todo[key]
                try:
                    result = future.result()
                except Exception as err:  # one failing job must not stop the others
                    detail = "".join(traceback.format_exception_only(type(err), err)).strip()
                    outcomes[key] = JobOutcome(
                        job, None, f"{detail} (params: {job.description()})", False
                    )
                else:
                    cache.put(job, result)
                    outcomes[key] = JobOutcome(job, result, None, cached=False)
                bar.update()
        except KeyboardInterrupt:
            # finished jobs are in the cache (a rerun resumes); the running ones are dropped
            for future in futures:
                future.cancel()
            if client is None:
                _stop_workers(executor)
            raise
        finally:
            executor.shutdown(
                wait=True, cancel_futures=True
            ) if client is None else executor.shutdown(wait=True)
            if client is not None:
                client.close()
            bar.close()
    return [outcomes[job.key()] for job in jobs]
