"""The one run pipeline: a typed run specification in, a result out, with checkpoints, resumes,
interruptions and recordings handled the same way for every caller (the command line, the
reproduction, the studies, the environments)."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import learning.explore as exploration
from haptics.files import atomic_write
from haptics.interface import World
from haptics.rules.hands import rules_for
from haptics.rules.table import compile_rules
from haptics.worlds import WorldFactory, needs_rules
from learning import checkpoint as ckpt
from learning.explore import ExploreResult, LearnerFactory
from learning.reach import ReachResult, new_state, random_walk_with_memory
from learning.reach import compiled as engine
from learning.reach import run as reach_run
from learning.seeding import streams
from studies.checkpoints import Checkpoint
from studies.specs import ExploreSpec, ReachSpec, explore_as_dict, explore_context, reach_as_dict, reach_context
from studies.summaries import explore_summary, reach_summary

if TYPE_CHECKING:  # loaded by the commands that record
    from haptics.recording import Recorder

Progress = Callable[[int], None]
CHECKPOINT_EVERY = 120.0
"""Seconds between checkpoints of a long run."""


@contextlib.contextmanager
def interruptible() -> Iterator[Callable[[], bool]]:
    """While inside, SIGINT and SIGTERM ask the run to stop at its next step (it then saves a
    checkpoint and closes its files) instead of killing it; yields the question ``stop()``."""
    stopping = {"flag": False}

    def on_signal(signum, frame) -> None:
        stopping["flag"] = True

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield lambda: stopping["flag"]
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class Saver:
    """Is offered a checkpoint at every step of a run and writes one every ``every`` seconds:
    the learner's arrays and facts (``state_arrays(state)``), the world's snapshot, and
    ``facts`` (the run's specification and context)."""

    def __init__(
        self, checkpoint: Checkpoint | None, world: World, state_arrays: Callable, facts: dict, every: float
    ) -> None:
        self.checkpoint, self.world, self.state_arrays = checkpoint, world, state_arrays
        self.facts, self.every = facts, every
        self.last = time.perf_counter()

    @property
    def enabled(self) -> bool:
        return self.checkpoint is not None and hasattr(self.world, "snapshot")

    def offer(self, state) -> None:
        if time.perf_counter() - self.last >= self.every:
            self.save(state)

    def save(self, state, **more) -> None:
        arrays, facts = self.state_arrays(state)
        self.checkpoint.write(arrays, {**facts, **self.facts, **more}, self.world)
        self.last = time.perf_counter()


# -- exploration ----------------------------------------------------------------------------------


@dataclasses.dataclass
class ExploreOutcome:
    """What an exploration run left: its summary (the JSON of ``haptics explore``) and result,
    or, when it was interrupted, where its checkpoint is."""

    summary: dict | None
    result: ExploreResult | None
    world: World | None
    """The world it ran in (None: split over worker processes, each with its own)."""
    interrupted: bool = False
    checkpoint: Checkpoint | None = None


def run_explore(
    spec: ExploreSpec,
    *,
    factory: WorldFactory | None = None,
    recorder: Recorder | None = None,
    progress: Progress | None = None,
    checkpoint: Checkpoint | None = None,
    resume: bool = False,
    stop: Callable[[], bool] | None = None,
    learner: LearnerFactory | None = None,
    context: dict | None = None,
    checkpoint_every: float = CHECKPOINT_EVERY,
    outputs: dict | None = None,
) -> ExploreOutcome:
    """Explore as ``spec`` says: build the world, run (or resume, from ``checkpoint``) to the end
    or until ``stop()``, and summarise. ``checkpoint`` is written every ``checkpoint_every``
    seconds and when the run stops early, and removed when it ends; ``learner`` builds another
    learner than the configuration's (a diagnostic's); ``context`` adds facts to the result, and
    ``outputs`` (where the caller will write the result) is kept in the checkpoint for a resume."""
    started = time.perf_counter()
    factory = factory or WorldFactory(spec.world)
    world = factory([streams(s).landmarks for s in spec.seeds])
    context = {**explore_context(spec, factory), **(context or {})}
    if recorder is not None:
        recorder.attach(world)
        recorder.chance(1.0 / factory.obj.n_locations, float(world.surface.geodesic.mean()))
    state = exploration.new_state(world, spec.seeds, spec.config, learner)
    if resume:
        arrays, snapshot, facts = checkpoint.read()
        ckpt.restore_explore(state, arrays, facts)
        world.restore(snapshot)
    if progress is not None and state.steps_done:
        progress(state.steps_done)
    facts = {"spec": explore_as_dict(spec), "context": context, "outputs": outputs or {}}
    saver = Saver(checkpoint, world, ckpt.explore_arrays, facts, checkpoint_every)
    held_out = spec.heldout_placement
    moved = None if held_out is None else (lambda w: w.set_placement(held_out))
    offer = saver.offer if saver.enabled else None
    done = exploration.run(state, world, progress, recorder, before_heldout=moved, checkpoint=offer, stop=stop)
    if not done:
        if saver.enabled:
            saver.save(state)
        return ExploreOutcome(None, None, world, interrupted=True, checkpoint=checkpoint if saver.enabled else None)
    result = exploration.result(state, world)
    if recorder is not None:
        recorder.snapshot(result.hit_map[recorder.hand], spec.config.total_steps - 1)
    summary = explore_summary(result, context)
    summary["wall_s"] = time.perf_counter() - started
    stats = getattr(world, "stats", None)
    if stats is not None:
        summary["physics"] = dataclasses.asdict(stats)
    if checkpoint is not None:
        checkpoint.remove()
    return ExploreOutcome(summary, result, world, checkpoint=None)


# -- goal-oriented learning -------------------------------------------------------------------------


@dataclasses.dataclass
class ReachOutcome:
    """What a goal-oriented run left: the model's and the baseline's epochs, the optimum, the
    summary (the JSON of ``haptics reach``), or, when it was interrupted, nothing but its state."""

    result: ReachResult | None
    summary: dict | None
    baseline_attempts: np.ndarray | None = None
    baseline_reward: np.ndarray | None = None
    optimum: int | None = None
    interrupted: bool = False
    saved: bool = False
    """An interrupted run's checkpoint was written (its world can be checkpointed)."""


def optimum(factory: WorldFactory) -> int:
    """The shortest legal action sequence from the RL start to the goal (BFS on the rules)."""
    obj = needs_rules(factory.obj, "goal-oriented learning")
    return len(compile_rules(rules_for("articulated", obj)).shortest_to_goal())


def baseline(factory: WorldFactory, seeds, epochs: int, max_attempts: int) -> tuple[np.ndarray, np.ndarray]:
    """The random walk with memory over ``epochs`` epochs per seed, on the run's table world
    (``table`` for a table run, the reference rules otherwise: live physics would take hours)."""
    walk = factory.with_world("table" if factory.spec.world == "table" else "reference", landmarks=0)
    empty = np.random.default_rng(0)
    return random_walk_with_memory(lambda n: walk([empty] * n), seeds, epochs, max_attempts)


def run_reach(
    spec: ReachSpec,
    out: Path | None = None,
    *,
    factory: WorldFactory | None = None,
    recorder: Recorder | None = None,
    progress: Progress | None = None,
    resume: bool = False,
    stop: Callable[[], bool] | None = None,
    context: dict | None = None,
    checkpoint_every: float = CHECKPOINT_EVERY,
) -> ReachOutcome:
    """Goal-oriented learning as ``spec`` says, then the baseline, the optimum and the summary.

    With ``out`` (a folder), the run checkpoints there (every ``checkpoint_every`` seconds, on
    ``stop()`` and at the end) and writes ``epochs.csv.gz``, ``reach.png`` and ``summary.json``;
    ``resume`` carries on from its checkpoint."""
    started = time.perf_counter()
    factory = factory or WorldFactory(spec.world)
    needs_rules(factory.obj, "goal-oriented learning")
    seeds, config = list(spec.seeds), spec.config
    world = factory([streams(s).landmarks for s in seeds])
    world.reset("rl")
    if recorder is not None:
        recorder.attach(world, motions=False)
    state = new_state(world, seeds, config)
    checkpoint = None if out is None else Checkpoint(out)
    if resume:
        arrays, snapshot, facts = checkpoint.read()
        ckpt.restore_reach(state, arrays, facts)
        world.restore(snapshot)
    context = {**reach_context(spec, factory), **(context or {})}
    if config.mode == "plan":
        context["engine"] = "planner"
    else:
        context["engine"] = "compiled" if engine.usable(world) and config.learner.name == "msom" else "torch"
    saver = Saver(
        checkpoint, world, ckpt.reach_arrays, {"spec": reach_as_dict(spec), "context": context}, checkpoint_every
    )
    if progress is not None:
        progress(int(np.minimum(state.epoch, config.epochs).sum()))
    offer = saver.offer if saver.enabled else None
    result = reach_run(state, world, progress=progress, checkpoint=offer, stop=stop)
    if stop is not None and stop() and (state.epoch < config.epochs).any():
        if saver.enabled:
            saver.save(state)
        return ReachOutcome(None, None, interrupted=True, saved=saver.enabled)
    base_attempts, base_reward = baseline(factory, seeds, config.epochs, config.max_attempts)
    best = optimum(factory)
    walk_world = "table" if spec.world.world == "table" else "reference"
    context = {**context, "baseline_world": walk_world, "config": config.as_dict()}
    if recorder is not None:
        recorder.reach_curves(result.attempts, result.reward, base_attempts, base_reward, best)
    summary = reach_summary(result.attempts, result.reward, base_attempts, best, context)
    summary["wall_s"] = time.perf_counter() - started
    if out is not None:
        write_reach_outputs(out, spec, result, base_attempts, base_reward, best, summary, factory.obj.name)
        if saver.enabled:
            saver.save(state, context={**context, "complete": True})
    return ReachOutcome(result, summary, base_attempts, base_reward, best)


def write_reach_outputs(out: Path, spec, result, base_attempts, base_reward, best: int, summary: dict, name: str):
    """``epochs.csv.gz`` (every epoch of every seed, model and baseline), ``reach.png`` (Figure
    6) and ``summary.json``."""
    from studies.figures import reach_figure  # matplotlib: loaded only where a figure is drawn

    config, seeds = spec.config, list(spec.seeds)
    stages = np.where(np.arange(config.epochs) < config.representation_epochs, 1, 2)
    rows = np.column_stack(
        [
            np.repeat(seeds, config.epochs),
            np.tile(np.arange(1, config.epochs + 1), len(seeds)),
            np.tile(stages, len(seeds)),
            result.attempts.ravel(),
            result.reward.ravel(),
            base_attempts.ravel(),
            base_reward.ravel(),
        ]
    )
    np.savetxt(
        out / "epochs.csv.gz",
        rows,
        fmt="%d",
        delimiter=",",
        header="seed,epoch,stage,attempts,reward,baseline_attempts,baseline_reward",
        comments="",
    )
    landmarks = summary["config"]["landmarks"]
    title = f"{name}, {spec.world.world} world, {landmarks} landmarks, {config.mode} mode, {len(seeds)} seeds"
    reach_figure(result.attempts, result.reward, base_attempts, base_reward, best, title, out / "reach.png")
    atomic_write(out / "summary.json", json.dumps(summary, indent=2) + "\n")
