"""Sweeps: lists of independent runs, in a local process pool or as Ray tasks, resumable.

A run is a name and the parameters of one call of a module-level function (so that it can be
sent to another process or machine). Each run's result is written (atomically, as JSON) the
moment it finishes, so an interrupted sweep resumes where it stopped: finished runs are
read back, not run again. A run that raises (or whose process dies) is reported and tried
once more; if it fails again it is recorded as failed and the others go on. A run's result
depends only on its parameters (its seeds are in them), so the backend changes nothing.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import multiprocessing
import os
from collections.abc import Callable, Sequence
from pathlib import Path

from haptics.files import atomic_write


@dataclasses.dataclass(frozen=True)
class Run:
    name: str
    """Unique within a sweep; the file name of its result."""
    params: dict
    cost: float = 1.0
    """Relative cost, for the progress bar's ETA."""


@dataclasses.dataclass
class SweepResult:
    results: dict[str, dict]
    failed: dict[str, str]
    """Runs that failed twice, and their last error."""
    resumed: list[str]
    """Runs whose results were already on disk."""


class BadSweep(ValueError):
    """A sweep that cannot start (duplicate run names, unknown backend...)."""


def _call(fn: Callable[[dict], dict], params: dict) -> dict:
    return fn(params)


def run_sweep(
    runs: Sequence[Run],
    fn: Callable[[dict], dict],
    directory: Path,
    backend: str = "local",
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    log: Callable[[str], None] = print,
    retries: int = 1,
) -> SweepResult:
    """Run every run not yet in ``directory`` with ``fn(params)``.

    ``backend``: ``local`` (a process pool of ``workers``, default all cores), ``ray-local``
    (a Ray instance started here with ``workers`` CPUs) or ``ray:ADDRESS`` (an existing Ray
    cluster; ``ray:auto`` finds it).
    """
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise BadSweep("run names must be unique")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    resumed = []
    for r in runs:
        path = directory / f"{r.name}.json"
        if path.exists():
            try:
                results[r.name] = json.loads(path.read_text())
                resumed.append(r.name)
                if progress:
                    progress(r.cost)
            except (OSError, json.JSONDecodeError):
                log(f"sweep: {path} is unreadable; running {r.name} again")
    todo = [r for r in runs if r.name not in results]
    failed: dict[str, str] = {}
    if todo:
        workers = workers or max(1, len(os.sched_getaffinity(0)))
        if backend == "local":
            _local(todo, fn, directory, workers, results, failed, progress, log, retries)
        elif backend == "ray-local" or backend.startswith("ray:"):
            _ray(todo, fn, directory, backend, workers, results, failed, progress, log, retries)
        else:
            raise BadSweep(f"unknown backend {backend!r}: use local, ray-local or ray:ADDRESS")
    return SweepResult(results=results, failed=failed, resumed=resumed)


def _finish(run: Run, result: dict, directory: Path, results: dict, progress) -> None:
    atomic_write(directory / f"{run.name}.json", json.dumps(result) + "\n")
    results[run.name] = result
    if progress:
        progress(run.cost)


def _local(todo, fn, directory, workers, results, failed, progress, log, retries) -> None:
    attempts = {r.name: 0 for r in todo}
    pending = list(todo)
    context = multiprocessing.get_context("spawn")  # no torch or MuJoCo state shared with the parent
    while pending:  # a new pool only when a process of the last one died
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=context) as pool:
            futures = {pool.submit(_call, fn, r.params): r for r in pending}
            pending = []
            broken = False
            while futures:
                done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
                for future in done:
                    run = futures.pop(future)
                    try:
                        result = future.result()
                    except cf.process.BrokenProcessPool:
                        broken = True  # a process died: every run in flight gets another go, in a new pool
                        attempts[run.name] += 1
                        _retry_or_fail(run, "its process died", attempts, retries, pending, failed, log)
                        continue
                    except Exception as e:
                        attempts[run.name] += 1
                        again: list = []
                        _retry_or_fail(run, f"{type(e).__name__}: {e}", attempts, retries, again, failed, log)
                        if broken:
                            pending.extend(again)
                        else:  # the pool is sound: the retry goes to one of its processes
                            futures.update({pool.submit(_call, fn, r.params): r for r in again})
                        continue
                    _finish(run, result, directory, results, progress)
            if broken:
                pool.shutdown(cancel_futures=True)


def _retry_or_fail(run, error, attempts, retries, pending, failed, log) -> None:
    if attempts[run.name] <= retries:
        log(f"sweep: run {run.name} failed ({error}); trying it again")
        pending.append(run)
    else:
        log(f"sweep: run {run.name} failed again ({error}); going on without it")
        failed[run.name] = error


def _ray(todo, fn, directory, backend, workers, results, failed, progress, log, retries) -> None:
    try:
        import ray
    except ImportError:
        raise BadSweep("Ray is not installed (it is an extra: pip install -e '.[ray]'); run locally instead") from None

    started_here = False
    if not ray.is_initialized():
        if backend == "ray-local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=backend.removeprefix("ray:"), log_to_driver=False)
        started_here = True
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_call)
        attempts = {r.name: 0 for r in todo}
        refs = {task.remote(fn, r.params): r for r in todo}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            ref = done[0]
            run = refs.pop(ref)
            try:
                result = ray.get(ref)
            except Exception as e:  # RayTaskError, WorkerCrashedError...
                attempts[run.name] += 1
                again: list = []
                cause = e.cause if hasattr(e, "cause") and e.cause is not None else e
                _retry_or_fail(run, f"{type(cause).__name__}: {cause}", attempts, retries, again, failed, log)
                for r in again:
                    refs[task.remote(fn, r.params)] = r
                continue
            _finish(run, result, directory, results, progress)
    finally:
        if started_here:
            ray.shutdown()
