"""An exploration of many seeds split over worker processes, one per core.

A seed's hand and learner depend on nothing but that seed (``ExploreSpec.seeds``: the same
figures alone or batched with others), so the seeds are cut into contiguous parts, each part
explored by ``run_explore`` in its own process pinned to its own core (its physics on one
thread), and the parts' results are put back together in seed order. Everything a step runs
(the physics, the learner, the bookkeeping between rollouts) then runs on every core, where a
single process keeps the second core idle while its learner runs; but each part pays the
learner's cost per step, which hardly depends on how many seeds it holds (measured in
docs/decisions.md, "Cheaper physics steps").
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import queue
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from haptics.physics.hands import PhysicsStats
from haptics.worlds import WorldFactory
from learning.explore import ExploreResult, PhaseTrace
from studies.pipeline import ExploreOutcome, run_explore
from studies.specs import ExploreSpec, explore_context
from studies.summaries import explore_summary

POLL_SECONDS = 0.2
"""How often the parent reads the workers' progress."""


def parts(seeds: Sequence[int], workers: int) -> list[tuple[int, ...]]:
    """``seeds`` cut into at most ``workers`` contiguous parts of sizes differing by one at most."""
    k = max(1, min(int(workers), len(seeds)))
    return [tuple(int(s) for s in chunk) for chunk in np.array_split(np.asarray(seeds), k) if len(chunk)]


def merge(results: Sequence[ExploreResult]) -> ExploreResult:
    """The results of parts of one run's seeds, in order, as the run's result."""
    first = results[0]

    def traces(get) -> PhaseTrace | None:
        got = [get(r) for r in results]
        if got[0] is None:
            return None
        fields = [f.name for f in dataclasses.fields(PhaseTrace)]
        return PhaseTrace(**{f: np.concatenate([getattr(t, f) for t in got]) for f in fields})

    return dataclasses.replace(
        first,
        seeds=[s for r in results for s in r.seeds],
        online=[f for r in results for f in r.online],
        held_out=None if first.held_out is None else [f for r in results for f in r.held_out],
        online_trace=traces(lambda r: r.online_trace),
        held_out_trace=traces(lambda r: r.held_out_trace),
        hit_map=np.concatenate([r.hit_map for r in results]),
    )


def _part(spec: ExploreSpec, core: int | None, ticks) -> tuple[ExploreResult, dict | None]:
    """One worker: explore ``spec`` (a part of the seeds) pinned to ``core``; its result and
    physics counters. Progress goes to the parent through ``ticks``."""
    if core is not None:
        os.sched_setaffinity(0, {core})
    import torch

    torch.set_num_threads(1)
    outcome = run_explore(spec, progress=ticks.put)
    return outcome.result, outcome.summary.get("physics")


class Interrupted(Exception):
    """The run was stopped (Ctrl-C) before every part had finished."""


def run_split(
    spec: ExploreSpec,
    workers: int,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> tuple[ExploreResult, dict | None]:
    """Explore ``spec`` with its seeds split over ``workers`` processes; the merged result and
    the summed physics counters (None on a world without physics). ``progress(n)`` is told of
    steps done by every part; ``stop()`` true (or a part stopped by Ctrl-C) raises ``Interrupted``."""
    chunks = parts(spec.seeds, workers)
    allowed = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    context = multiprocessing.get_context("spawn")  # no threads or locks of this process inherited
    with context.Manager() as manager, ProcessPoolExecutor(len(chunks), mp_context=context) as pool:
        ticks = [manager.Queue() for _ in chunks]
        jobs = [
            pool.submit(
                _part,
                dataclasses.replace(spec, seeds=chunk),
                allowed[k % len(allowed)] if len(allowed) >= len(chunks) else None,
                ticks[k],
            )
            for k, chunk in enumerate(chunks)
        ]
        done = np.zeros(len(chunks), dtype=np.int64)
        told = 0
        while not all(j.done() for j in jobs) or any(not q.empty() for q in ticks):
            if stop is not None and stop():
                for j in jobs:
                    j.cancel()
                raise Interrupted(f"stopped with {int(done.min())} of {spec.config.total_steps} steps done")
            for k, q in enumerate(ticks):
                try:
                    while True:
                        done[k] += q.get(timeout=POLL_SECONDS / len(ticks))
                except queue.Empty:
                    pass
            if progress is not None and done.min() > told:  # the run is as far as its slowest part
                progress(int(done.min() - told))
                told = int(done.min())
        try:
            outs = [j.result() for j in jobs]
        except Exception as e:  # a part that Ctrl-C stopped
            if stop is not None and stop():
                raise Interrupted("stopped before every part had finished") from e
            raise
    results = [r for r, _ in outs]
    stats = [s for _, s in outs]
    if any(s is None for s in stats):
        return merge(results), None
    total = {f.name: sum(s[f.name] for s in stats) for f in dataclasses.fields(PhysicsStats)}
    return merge(results), total


def explore_split(
    spec: ExploreSpec,
    workers: int,
    factory: WorldFactory | None = None,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> ExploreOutcome:
    """``run_explore`` of ``spec`` with its seeds split over ``workers`` processes: the same
    summary and result (its ``world`` None: each part had its own), no recording, no checkpoint."""
    started = time.perf_counter()
    context = explore_context(spec, factory or WorldFactory(spec.world))
    try:
        result, physics = run_split(spec, workers, progress, stop)
    except Interrupted:
        return ExploreOutcome(None, None, None, interrupted=True)
    summary = explore_summary(result, context)
    summary["wall_s"] = time.perf_counter() - started
    if physics is not None:
        summary["physics"] = physics
    return ExploreOutcome(summary, result, None)
