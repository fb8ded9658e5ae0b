"""Haptic exploration (docs/model.md section 6): a sequence learner, the next-action generator
and the place metrics.

One step: the generator proposes action probabilities from the current pattern; an action is
sampled proportionally among those not yet tried at this step; the world tries it; the
generator learns whether it was allowed; refused ones are followed by another sample, until
one is allowed. The executed action's x(t) goes to the learner, and the metrics score the new
pattern against the hit map as it stood before this step, then add the step to it. A hand that
has tried every action of a step and had none allowed is at a dead end (a crevice, a spike of a
curved object), and so is one that only its joints can move (``learning.dead_ends``): it is put
elsewhere (``World.reset`` of that hand, drawn from the phase's own stream), starts a new
sequence there, and the step goes on.

A run is an ``ExploreState`` stepped to its end by ``run``: the online phase (learning), then
the held-out phase (everything frozen, a fresh start). Everything a run needs to go on lives in
the state, so that a run can be checkpointed between any two steps and resumed exactly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from haptics.interface import NoActionAllowed, World
from learning import learners
from learning.dead_ends import DeadEnds
from learning.generator import ActionGenerator, GeneratorConfig
from learning.learners import LearnerConfig, MSOMConfig, SequenceLearner
from learning.metrics import HitMap, Levels, chance, expected_geodesic, symmetry_ceiling, top_h_hit
from learning.seeding import Streams, streams

Progress = Callable[[int], None]
"""Called with the number of steps just completed (for a progress bar)."""
LearnerFactory = Callable[[World, Sequence[np.random.Generator]], SequenceLearner]
"""Builds the run's learner for its world, from one generator per hand (``Streams.msom``)."""

ONLINE, HELD_OUT, DONE = "online", "held-out", "done"
"""The phases of a run."""
MAX_PLACEMENTS = 100
"""Placements one hand may be given within one step (each after every action was refused at the
last) before the world counts as broken (``NoActionAllowed``); a world that cannot place a hand
anywhere says so itself first."""


@dataclasses.dataclass(frozen=True)
class StepView:
    """What an observer (a recording) sees of one exploration step, after it was scored."""

    phase: str
    """``online`` or ``held-out``."""
    step: int
    """Steps since the run began (held-out steps count on from the online ones)."""
    x: np.ndarray
    """``[B, m]`` the executed action's input vector."""
    pattern: np.ndarray
    """``[B, n]`` the learner's activity."""
    winner: np.ndarray
    location: np.ndarray
    """``[B]`` ground-truth location (read from the world for the metrics)."""
    hit: np.ndarray
    """``[B]`` this step's P_max score."""
    d_geodesic: np.ndarray
    tries: np.ndarray
    """``[B]`` attempts this step took (refused ones included)."""
    hit_map: HitMap
    """The hit map after this step (read it, do not change it)."""


class Observer(Protocol):
    """Watches a run without steering it (e.g. ``haptics.recording.Recorder``)."""

    def explore_step(self, view: StepView) -> None: ...


class BadConfig(ValueError):
    """A run configuration that cannot be run (no steps, a window of zero...)."""


@dataclasses.dataclass(frozen=True)
class ExploreConfig:
    """An exploration run; defaults are the ones recorded in docs/decisions.md."""

    steps: int = 20_000
    """Executed actions of online exploration (learning)."""
    window: int = 1_000
    """phi: the sliding window of P_max and D_geodesic, in steps (the final window is reported)."""
    heldout_steps: int = 1_000
    """Steps of the frozen held-out evaluation from a fresh random start (0: none)."""
    top_h: int = 3
    """h of the top-h P_max reported beside P_max."""
    learner: LearnerConfig = dataclasses.field(default_factory=MSOMConfig)
    """The sequence learner and its configuration: ``MSOMConfig`` (the paper's),
    ``HopfieldConfig`` or ``CloneConfig`` (``learning.learners``)."""
    generator: GeneratorConfig = dataclasses.field(default_factory=GeneratorConfig)

    def __post_init__(self) -> None:
        if not callable(getattr(self.learner, "build", None)):
            raise BadConfig(f"learner must be a learner configuration (learning.learners), got {self.learner!r}")
        if self.steps < 1:
            raise BadConfig(f"steps must be at least 1, got {self.steps}")
        if self.window < 1:
            raise BadConfig(f"window must be at least 1, got {self.window}")
        if self.heldout_steps < 0:
            raise BadConfig(f"heldout_steps must be 0 or more, got {self.heldout_steps}")
        if self.top_h < 1:
            raise BadConfig(f"top_h must be at least 1, got {self.top_h}")

    @property
    def total_steps(self) -> int:
        return self.steps + self.heldout_steps

    def as_dict(self) -> dict:
        """The configuration as results and checkpoints hold it (the learner with its name)."""
        return {**dataclasses.asdict(self), "learner": learners.as_dict(self.learner)}

    @staticmethod
    def from_dict(data: dict) -> ExploreConfig:
        """The configuration ``as_dict`` wrote."""
        c = dict(data)
        c["learner"] = learners.from_dict(c["learner"])
        c["generator"] = GeneratorConfig(**c["generator"])
        return ExploreConfig(**c)


@dataclasses.dataclass
class PhaseTrace:
    """Per-step series of one phase (online or held-out), ``[B, T]`` each."""

    hit: np.ndarray
    """1 where the most probable location was the actual one (ties scored in expectation)."""
    hit_top: np.ndarray
    """The same for the top-h locations."""
    d_geodesic: np.ndarray
    """Eq. (11) at each step."""
    location: np.ndarray
    """Actual location at each step (int)."""
    winner: np.ndarray
    """The learner's winner at each step (int)."""
    tries: np.ndarray
    """Actions tried at each step, the executed one included (int)."""

    @staticmethod
    def empty(batch: int, steps: int) -> PhaseTrace:
        return PhaseTrace(
            hit=np.zeros((batch, steps)),
            hit_top=np.zeros((batch, steps)),
            d_geodesic=np.zeros((batch, steps)),
            location=np.zeros((batch, steps), dtype=np.int64),
            winner=np.zeros((batch, steps), dtype=np.int64),
            tries=np.zeros((batch, steps), dtype=np.int64),
        )


@dataclasses.dataclass(frozen=True)
class Figures:
    """One phase's figures for one hand, beside its reference levels."""

    p_max: float
    p_max_top: float
    d_geodesic: float
    ceiling: Levels
    """Symmetry ceiling (and D floor) for the visits scored."""
    first_try_allowed: float
    """Fraction of scored steps whose first sampled action was allowed (generator quality)."""


@dataclasses.dataclass
class ExploreResult:
    """Figures for each seed of a batch, and the traces they come from."""

    seeds: list[int]
    config: ExploreConfig
    chance: Levels
    online: list[Figures]
    held_out: list[Figures] | None
    online_trace: PhaseTrace
    held_out_trace: PhaseTrace | None
    hit_map: np.ndarray
    """``[B, units, p]`` final hit map."""


@dataclasses.dataclass
class ExploreState:
    """Everything an exploration run needs to go on (what a checkpoint saves)."""

    config: ExploreConfig
    seeds: list[int]
    streams: list[Streams]
    learner: SequenceLearner
    generator: ActionGenerator
    hits: HitMap
    online: PhaseTrace
    held_out: PhaseTrace | None
    phase: str = ONLINE
    """``online``, ``held-out`` or ``done``."""
    t: int = 0
    """Steps done in the current phase."""
    pattern: np.ndarray | None = None
    """``[B, n]`` each hand's current pattern."""
    dead_ends: DeadEnds | None = None
    """What each hand has tried since it last moved, and where its joints alone took it."""

    @property
    def steps_done(self) -> int:
        """Steps done in all, both phases."""
        if self.phase == ONLINE:
            return self.t
        if self.phase == HELD_OUT:
            return self.config.steps + self.t
        return self.config.total_steps

    def phase_rngs(self) -> list[np.random.Generator]:
        """The generators that sample this phase's actions."""
        return [r.actions if self.phase == ONLINE else r.heldout for r in self.streams]


def sample_untried(
    probs: np.ndarray, tried: np.ndarray, rows: np.ndarray, rngs: Sequence[np.random.Generator]
) -> np.ndarray:
    """For each hand in ``rows``, an untried action drawn proportionally to ``probs``."""
    weights = np.where(tried, 0.0, probs)
    total = weights.sum(axis=1)
    dead = (total <= 0) & ~tried.all(axis=1)  # all remaining outputs underflowed: uniform
    weights[dead] = (~tried[dead]).astype(np.float64)
    total[dead] = weights[dead].sum(axis=1)
    u = np.zeros(len(probs))
    u[rows] = [rngs[b].random() for b in np.flatnonzero(rows)]
    return (np.cumsum(weights, axis=1) <= (u * total)[:, None]).sum(axis=1).clip(0, probs.shape[1] - 1)


def default_learner(config: ExploreConfig) -> LearnerFactory:
    """The learner of ``config.learner``, built for the world's x(t)."""
    return lambda world, rngs: config.learner.build(world.input_size, len(world.action_names), rngs)


def new_state(
    world: World, seeds: Sequence[int], config: ExploreConfig, learner: LearnerFactory | None = None
) -> ExploreState:
    """A run at its start, the hands put at their random starts. ``world`` must have been made
    with each seed's landmark stream (``streams(seed).landmarks``), one hand per seed."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise BadConfig("need at least one seed")
    if world.batch_size != len(seeds):
        raise BadConfig(f"the world holds {world.batch_size} hands for {len(seeds)} seeds")
    rng = [streams(s) for s in seeds]
    model = (learner or default_learner(config))(world, [r.msom for r in rng])
    generator = ActionGenerator(
        config.generator, model.pattern_size, len(world.action_names), [r.generator_seed for r in rng]
    )
    state = ExploreState(
        config=config,
        seeds=seeds,
        streams=rng,
        learner=model,
        generator=generator,
        hits=HitMap(len(seeds), model.pattern_size, world.surface.n_locations),
        online=PhaseTrace.empty(len(seeds), config.steps),
        held_out=None,
        dead_ends=DeadEnds(world.action_names, len(seeds), world.input_size),
    )
    world.reset("random", [r.start for r in rng])
    _start_phase(state)
    return state


def _start_phase(state: ExploreState) -> None:
    state.t = 0
    state.pattern = state.learner.initial_pattern()
    state.learner.reset_context()
    if state.dead_ends is not None:
        state.dead_ends.placed(np.ones(len(state.seeds), bool))


def _freeze(state: ExploreState) -> None:
    """Learning ends: learner, generator and hit map stop changing (the held-out phase)."""
    state.learner.learning = state.generator.learning = False
    state.hits.frozen = True


def step(state: ExploreState, world: World, observer: Observer | None = None) -> None:
    """One step of the current phase, for every hand."""
    trace = state.online if state.phase == ONLINE else state.held_out
    t, rngs = state.t, state.phase_rngs()
    batch = world.batch_size
    learner, generator, hits = state.learner, state.generator, state.hits
    ends = state.dead_ends
    pending = np.ones(batch, bool)
    x = np.zeros((batch, world.input_size))
    placed = np.zeros(batch, dtype=np.int64)
    while pending.any():
        stuck = pending & ends.stuck()
        if stuck.any():
            # A dead end (a crevice, a spike; a hand its joints alone can move): nothing leads
            # anywhere from here, so the hand is put elsewhere, drawn from the phase's own stream,
            # and starts a new sequence there.
            placed[stuck] += 1
            if placed.max() > MAX_PLACEMENTS:
                raise NoActionAllowed(
                    f"step {t}: a hand was placed {MAX_PLACEMENTS} times and no action was allowed at any placement"
                )
            world.reset("random", rngs, rows=stuck)
            learner.reset_context(stuck)
            state.pattern = np.where(stuck[:, None], learner.initial_pattern(), state.pattern)
            ends.placed(stuck)
        hidden, probs = generator.forward(state.pattern)
        action = sample_untried(probs.numpy(), ends.tried, pending, rngs)
        percept = world.step(action, active=pending)
        generator.train(state.pattern, hidden, probs, action, percept.allowed, pending)
        learner.refused(action, pending & ~percept.allowed)
        ends.record(action, percept.allowed, percept.x, pending)
        trace.tries[pending, t] += 1
        x[percept.allowed] = percept.x[percept.allowed]
        pending &= ~percept.allowed
    state.pattern, winner = learner.step(x)
    location = world.locations()
    posterior = hits.posterior(state.pattern)  # the hit map before this step
    trace.hit[:, t] = top_h_hit(posterior, location, 1)
    trace.hit_top[:, t] = top_h_hit(posterior, location, state.config.top_h)
    trace.d_geodesic[:, t] = expected_geodesic(posterior, location, world.surface.geodesic)
    trace.location[:, t] = location
    trace.winner[:, t] = winner
    hits.add(winner, location)
    if observer is not None:
        observer.explore_step(
            StepView(
                phase=state.phase,
                step=state.steps_done,
                x=x,
                pattern=state.pattern,
                winner=winner,
                location=location,
                hit=trace.hit[:, t],
                d_geodesic=trace.d_geodesic[:, t],
                tries=trace.tries[:, t],
                hit_map=hits,
            )
        )
    state.t += 1


def run(
    state: ExploreState,
    world: World,
    progress: Progress | None = None,
    observer: Observer | None = None,
    before_heldout: Callable[[World], None] | None = None,
    checkpoint: Callable[[ExploreState], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> bool:
    """Step ``state`` to the end of the run; true when it got there.

    ``observer.explore_step`` sees every step once it is scored (it cannot change the run).
    ``before_heldout(world)`` is called once learning has stopped, before the held-out phase's
    reset: an experiment's chance to change the world (stand the object elsewhere).
    ``checkpoint(state)`` is offered a save after every step, and ``stop()`` true ends the run
    early (the state is then between two steps, ready to save)."""
    cfg = state.config
    while state.phase != DONE:
        steps = cfg.steps if state.phase == ONLINE else cfg.heldout_steps
        if state.t >= steps:
            if state.phase == ONLINE and cfg.heldout_steps:
                _freeze(state)
                if before_heldout is not None:
                    before_heldout(world)
                world.reset("random", [r.heldout for r in state.streams])
                state.phase = HELD_OUT
                state.held_out = PhaseTrace.empty(len(state.seeds), cfg.heldout_steps)
                _start_phase(state)
            else:
                state.phase = DONE
            continue
        step(state, world, observer)
        every = max(1, steps // 200)
        if progress is not None and (state.t % every == 0 or state.t == steps):
            progress(state.t % every or every)
        if checkpoint is not None:
            checkpoint(state)
        if stop is not None and stop():
            return state.phase == DONE
    return True


def _figures(
    trace: PhaseTrace, orbits: Sequence[np.ndarray], geodesic: np.ndarray, window: int, h: int
) -> list[Figures]:
    """Figures over the last ``window`` steps of a phase, one per hand."""
    tail = slice(max(0, trace.hit.shape[1] - window), None)
    p = geodesic.shape[0]
    out = []
    for b in range(trace.hit.shape[0]):
        visits = np.bincount(trace.location[b, tail], minlength=p)
        out.append(
            Figures(
                p_max=float(trace.hit[b, tail].mean()),
                p_max_top=float(trace.hit_top[b, tail].mean()),
                d_geodesic=float(trace.d_geodesic[b, tail].mean()),
                ceiling=symmetry_ceiling(orbits[b], visits, geodesic, h),
                first_try_allowed=float((trace.tries[b, tail] == 1).mean()),
            )
        )
    return out


def result(state: ExploreState, world: World) -> ExploreResult:
    """The figures of a finished run."""
    if state.phase != DONE:
        raise BadConfig(f"the run has not finished: {state.steps_done} of {state.config.total_steps} steps done")
    cfg, surface, h = state.config, world.surface, state.config.top_h
    held = state.held_out
    return ExploreResult(
        seeds=state.seeds,
        config=cfg,
        chance=chance(surface.geodesic, h),
        online=_figures(state.online, surface.orbits, surface.geodesic, cfg.window, h),
        held_out=None if held is None else _figures(held, surface.orbits, surface.geodesic, cfg.heldout_steps, h),
        online_trace=state.online,
        held_out_trace=held,
        hit_map=state.hits.counts.copy(),
    )


def explore(
    make_world: Callable[[list[np.random.Generator]], World],
    seeds: Sequence[int],
    config: ExploreConfig,
    progress: Progress | None = None,
    observer: Observer | None = None,
    before_heldout: Callable[[World], None] | None = None,
    learner: LearnerFactory | None = None,
) -> ExploreResult:
    """Explore with one hand per seed, start to end; ``make_world`` is given each seed's
    landmark stream. ``learner`` builds the learner (default: ``config.learner``'s); see
    ``run`` for the other arguments."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise BadConfig("need at least one seed")
    world = make_world([streams(s).landmarks for s in seeds])
    state = new_state(world, seeds, config, learner)
    run(state, world, progress, observer, before_heldout)
    return result(state, world)
