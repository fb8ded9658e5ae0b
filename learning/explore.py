"""Haptic exploration (MODEL.md section 6): MSOM, next-action generator and the place metrics.

One step: the generator proposes action probabilities from the current MSOM pattern; an
action is sampled proportionally among those not yet tried at this step; the world tries it;
the generator learns whether it was allowed; refused ones are followed by another sample,
until one is allowed. The executed action's x(t) trains the MSOM, and the metrics score the
new pattern against the hit map as it stood before this step, then add the step to it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from haptics.world import NoActionAllowed, World
from learning.clone import CloneConfig
from learning.generator import ActionGenerator, GeneratorConfig
from learning.hopfield import HopfieldConfig
from learning.learner import LEARNERS, SequenceLearner, make_learner
from learning.metrics import HitMap, Levels, chance, expected_geodesic, symmetry_ceiling, top_h_hit
from learning.msom import MSOMConfig
from learning.seeding import Streams, streams

Progress = Callable[[int], None]
"""Called with the number of steps just completed (for a progress bar)."""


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
    """``[B, n^2]`` MSOM activity."""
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
    msom: MSOMConfig = dataclasses.field(default_factory=MSOMConfig)
    generator: GeneratorConfig = dataclasses.field(default_factory=GeneratorConfig)
    learner: str = "msom"
    """The sequence learner: ``msom`` (the paper's), ``hopfield`` (``learning.hopfield``) or
    ``clone`` (``learning.clone``)."""
    hopfield: HopfieldConfig = dataclasses.field(default_factory=HopfieldConfig)
    clone: CloneConfig = dataclasses.field(default_factory=CloneConfig)

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise BadConfig(f"unknown learner {self.learner!r}; learners are {', '.join(LEARNERS)}")
        if self.steps < 1:
            raise BadConfig(f"steps must be at least 1, got {self.steps}")
        if self.window < 1:
            raise BadConfig(f"window must be at least 1, got {self.window}")
        if self.heldout_steps < 0:
            raise BadConfig(f"heldout_steps must be 0 or more, got {self.heldout_steps}")
        if self.top_h < 1:
            raise BadConfig(f"top_h must be at least 1, got {self.top_h}")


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
    """MSOM winner at each step (int)."""
    tries: np.ndarray
    """Actions tried at each step, the executed one included (int)."""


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


def _run_phase(
    world: World,
    msom: SequenceLearner,
    generator: ActionGenerator,
    hits: HitMap,
    steps: int,
    rngs: Sequence[np.random.Generator],
    h: int,
    progress: Progress | None,
    observer: Observer | None = None,
    phase: str = "online",
    first_step: int = 0,
) -> PhaseTrace:
    batch, n_actions = world.batch_size, len(world.action_names)
    geodesic = world.surface.geodesic
    trace = PhaseTrace(
        hit=np.zeros((batch, steps)),
        hit_top=np.zeros((batch, steps)),
        d_geodesic=np.zeros((batch, steps)),
        location=np.zeros((batch, steps), dtype=np.int64),
        winner=np.zeros((batch, steps), dtype=np.int64),
        tries=np.zeros((batch, steps), dtype=np.int64),
    )
    pattern = msom.initial_pattern()
    msom.reset_context()
    every = max(1, steps // 200)
    for t in range(steps):
        tried = np.zeros((batch, n_actions), bool)
        pending = np.ones(batch, bool)
        x = np.zeros((batch, world.input_size))
        while pending.any():
            if tried[pending].all(axis=1).any():
                raise NoActionAllowed(f"step {t}: a hand has tried every action and none was allowed")
            hidden, probs = generator.forward(pattern)
            action = sample_untried(probs.numpy(), tried, pending, rngs)
            percept = world.step(action, active=pending)
            generator.train(pattern, hidden, probs, action, percept.allowed, pending)
            tried[pending, action[pending]] = True
            trace.tries[pending, t] += 1
            x[percept.allowed] = percept.x[percept.allowed]
            pending &= ~percept.allowed
        pattern, winner = msom.step(x)
        location = world.locations()
        posterior = hits.posterior(pattern)  # the hit map before this step
        trace.hit[:, t] = top_h_hit(posterior, location, 1)
        trace.hit_top[:, t] = top_h_hit(posterior, location, h)
        trace.d_geodesic[:, t] = expected_geodesic(posterior, location, geodesic)
        trace.location[:, t] = location
        trace.winner[:, t] = winner
        hits.add(winner, location)
        if observer is not None:
            observer.explore_step(
                StepView(
                    phase=phase,
                    step=first_step + t,
                    x=x,
                    pattern=pattern,
                    winner=winner,
                    location=location,
                    hit=trace.hit[:, t],
                    d_geodesic=trace.d_geodesic[:, t],
                    tries=trace.tries[:, t],
                    hit_map=hits,
                )
            )
        if progress is not None and ((t + 1) % every == 0 or t + 1 == steps):
            progress((t + 1) % every or every)
    return trace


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


def explore(
    make_world: Callable[[list[np.random.Generator]], World],
    seeds: Sequence[int],
    config: ExploreConfig,
    progress: Progress | None = None,
    observer: Observer | None = None,
    before_heldout: Callable[[World], None] | None = None,
) -> ExploreResult:
    """Explore with one hand per seed; ``make_world`` is given each seed's landmark stream.

    ``observer.explore_step`` sees every step once it is scored (it cannot change the run).
    ``before_heldout(world)`` is called once learning has stopped, before the held-out
    phase's reset: an experiment's chance to change the world (stand the object elsewhere)."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise BadConfig("need at least one seed")
    rng: list[Streams] = [streams(s) for s in seeds]
    world = make_world([r.landmarks for r in rng])
    if world.batch_size != len(seeds):
        raise BadConfig(f"the world holds {world.batch_size} hands for {len(seeds)} seeds")
    msom = make_learner(
        config.learner,
        config.msom,
        config.hopfield,
        world.input_size,
        len(world.action_names),
        [r.msom for r in rng],
        config.clone,
    )
    generator = ActionGenerator(
        config.generator, msom.pattern_size, len(world.action_names), [r.generator_seed for r in rng]
    )
    hits = HitMap(len(seeds), msom.pattern_size, world.surface.n_locations)
    surface, h = world.surface, config.top_h

    world.reset("random", [r.start for r in rng])
    online = _run_phase(
        world, msom, generator, hits, config.steps, [r.actions for r in rng], h, progress, observer, "online"
    )
    held = None
    if config.heldout_steps:
        msom.learning = generator.learning = False
        hits.frozen = True
        if before_heldout is not None:
            before_heldout(world)
        world.reset("random", [r.heldout for r in rng])
        rngs = [r.heldout for r in rng]
        held = _run_phase(
            world, msom, generator, hits, config.heldout_steps, rngs, h, progress, observer, "held-out", config.steps
        )
    return ExploreResult(
        seeds=seeds,
        config=config,
        chance=chance(surface.geodesic, h),
        online=_figures(online, surface.orbits, surface.geodesic, config.window, h),
        held_out=None if held is None else _figures(held, surface.orbits, surface.geodesic, config.heldout_steps, h),
        online_trace=online,
        held_out_trace=held,
        hit_map=hits.counts.copy(),
    )
