"""Which object is this? Telling objects apart by touch alone (issue 20; docs/model.md section 10).

Each object of a set is learnt on its own, by an exploration of that object alone (any
learner), then a **calibration walk**: the learner frozen, the hand trying actions drawn
uniformly among those not yet tried where it stands (and put down afresh as often as a trial
starts, so that the walk meets what the trials meet), and counting, for every unit of the
learner's pattern, what each action led to (its activity's share of the count). What an action
leads to, its **outcome**, is all the hand knows of it: refused, or the input x(t) felt after it
(the slip event, the hand's contact and bend, the landmarks). An object's model is its frozen
learner and that table:

    P_m(o | pattern, a) = sum_u pattern_u (C_m[u, a, o] + beta P_m(o | a)) / (N_m[u, a] + beta)
    P_m(o | a)          = (C_m[a, o] + 1 / V) / (N_m[a] + 1)

over a vocabulary of V outcomes (all those felt on any object of the set, and one for any
other): a unit seen often predicts from its own counts, one seen rarely from what the action
leads to anywhere on the object (a Dirichlet prior of strength beta centred there), so that a
model of few counts is not confidently wrong.

To identify, each object's learner follows what the hand feels on the unknown object, as if it
were its own; the belief over objects is Bayes' rule on the outcomes each one predicted, from a
uniform prior, each try's likelihood raised to the power ``evidence`` (0.5 by default). With
``localisation`` lambda below 1 (0.5 by default), a try's log-likelihood under a model is

    lambda log P_m(o | pattern, a) + (1 - lambda) log P_m(o | a):

where the learner has the hand, weighed against what the action leads to anywhere on the object
(a learner that can follow any walk fits the wrong object's walks too; docs/identify-notes.md). A
trial ends when the belief in one object reaches the threshold, or at the step limit; its
answer is the most believed object. A **step** is one try, refused or not.

Two policies choose the tries:

- ``random``: uniformly among the actions not yet tried since the hand last moved (a refused
  action is refused again where nothing moved);
- ``active``: the untried action whose outcome is expected to tell most about the object, the
  mutual information of the object and the outcome under the belief and the models' predictions
  (ties broken at random); a share ``active_random`` of its tries is drawn as the random
  policy draws them, since a greedy chooser shuttles between the places where the models
  disagree most and counts the same disagreement again and again.

No part of this reads the world's hidden state: the world is reached only through ``World``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from haptics.interface import World
from learning.dead_ends import DeadEnds
from learning.explore import ExploreConfig, new_state, run
from learning.learners import LearnerConfig, SequenceLearner, learner_config
from learning.learners.base import check_ranges
from learning.metrics import HitMap, top_h_hit

POLICIES = ("random", "active")
REFUSED = b"refused"
"""The outcome of a refused try (an allowed one is the bytes of its x(t) > 0.5)."""


class BadIdentify(ValueError):
    """An identification that cannot be run (no objects, models of different hands...)."""


@dataclasses.dataclass(frozen=True)
class IdentifyConfig:
    """How objects are learnt and told apart; defaults in docs/decisions.md."""

    learner: LearnerConfig = dataclasses.field(default_factory=lambda: learner_config("clone"))
    """The sequence learner each object's model is made of."""
    explore_steps: int = 3_000
    """Steps of each object's exploration (learning)."""
    calibration_steps: int = 50_000
    """Tries of each object's calibration walk (the learner frozen, outcomes counted)."""
    calibration_restart: int = 300
    """Tries after which the calibration walk's hand is put down elsewhere, as each trial's is
    (0: only at dead ends): what a hand meets after it is put down is counted as often as trials
    meet it. The default is ``max_steps``'s."""
    smoothing: float = 2.0
    """beta: the weight, in counts, of a unit's prior (what its action leads to on the object)."""
    evidence: float = 0.5
    """tau: the weight of one try's evidence in the belief (1: Bayes' rule as if tries were
    independent; below 1 for tries that tell the same thing again)."""
    localisation: float = 0.5
    """lambda: the share, in each try's log-likelihood, of the model's prediction where its
    learner has the hand, against what the action leads to anywhere on the object (1: the
    learner's alone; 0: the object's outcome frequencies alone, no learner)."""
    threshold: float = 0.9999
    """A trial ends once the belief in one object reaches this."""
    max_steps: int = 300
    """A trial ends after this many tries at the latest."""
    lift_every: int = 50
    """Tries after which a trial's hand is lifted and put down elsewhere, where the world puts it
    (0: only at dead ends). Where it lands it does not know: its learners forget their way, the
    belief stays. A walk from one start feels one region of the object, and one region of an
    object can feel like another object (docs/identify-notes.md)."""
    policy: str = "random"
    """``random`` or ``active`` (``POLICIES``)."""
    active_random: float = 0.5
    """The share of the active policy's tries drawn uniformly (untried actions), so that it does
    not shuttle between the two places its models disagree on most."""

    def __post_init__(self) -> None:
        bad = {
            "explore_steps": self.explore_steps >= 1,
            "calibration_steps": self.calibration_steps >= 1,
            "calibration_restart": self.calibration_restart >= 0,
            "smoothing": self.smoothing > 0,
            "evidence": 0 < self.evidence <= 1,
            "localisation": 0 <= self.localisation <= 1,
            "threshold": 0 < self.threshold <= 1,
            "max_steps": self.max_steps >= 1,
            "lift_every": self.lift_every >= 0,
            "policy": self.policy in POLICIES,
            "active_random": 0 <= self.active_random <= 1,
        }
        hint = "" if bad["policy"] else f" (policies are {', '.join(POLICIES)})"
        check_ranges(self, bad, BadIdentify, hint)


def outcome_key(allowed: bool, x: np.ndarray) -> bytes:
    """What one try felt, as a dictionary key."""
    return np.packbits(np.asarray(x) > 0.5).tobytes() if allowed else REFUSED


@dataclasses.dataclass
class ObjectModel:
    """One object as the hand learnt it: its frozen learner's state and its outcome counts."""

    name: str
    learner_arrays: dict[str, np.ndarray]
    """The learner's state after exploration (``SequenceLearner.arrays``, one hand)."""
    outcomes: list[bytes]
    """The outcomes felt in calibration, in the order of ``counts``' last axis."""
    counts: np.ndarray
    """``[units, actions, len(outcomes)]`` pattern-weighted counts of each outcome."""
    hit_map: np.ndarray | None = None
    """``[units, locations]`` the observer's hit map of the calibration walk (winner against the
    hand's true location, eq. 8): for scoring where the hand is thought to be, never for the
    belief over objects."""

    def arrays(self) -> dict[str, np.ndarray]:
        """The model as arrays for a checkpoint (``from_arrays`` reads them back)."""
        width = max([len(o) for o in self.outcomes] + [1])
        keys = np.zeros((len(self.outcomes), width + 1), dtype=np.uint8)
        for i, o in enumerate(self.outcomes):
            keys[i, 0] = len(o)
            keys[i, 1 : 1 + len(o)] = np.frombuffer(o, dtype=np.uint8)
        out = {**{f"learner_{k}": v for k, v in self.learner_arrays.items()}, "outcomes": keys, "counts": self.counts}
        return out if self.hit_map is None else {**out, "hit_map": self.hit_map}

    @staticmethod
    def from_arrays(name: str, arrays: dict[str, np.ndarray]) -> ObjectModel:
        keys = arrays["outcomes"]
        outcomes = [bytes(row[1 : 1 + int(row[0])]) for row in keys]
        learner = {k.removeprefix("learner_"): v for k, v in arrays.items() if k.startswith("learner_")}
        counts = np.asarray(arrays["counts"], dtype=np.float64)
        if counts.ndim != 3 or counts.shape[2] != len(outcomes):
            raise BadIdentify(f"the model of {name!r} has counts of shape {counts.shape} for {len(outcomes)} outcomes")
        hit_map = np.asarray(arrays["hit_map"], dtype=np.int64) if "hit_map" in arrays else None
        return ObjectModel(name, learner, outcomes, counts, hit_map)


def _location_given_unit(counts: np.ndarray) -> np.ndarray:
    """Eq. (8) of one hit map's counts ``[units, locations]``, as ``HitMap`` works it out."""
    hits = HitMap(1, *counts.shape)
    hits.load(counts[None])
    return hits.location_given_unit()[0]


def untried_choice(tried: np.ndarray, rng: np.random.Generator, score: np.ndarray | None = None) -> int:
    """An action not in ``tried``: uniformly, or among the best of ``score`` (ties at random)."""
    free = np.flatnonzero(~tried)
    if score is not None:
        best = score[free]
        free = free[best >= best.max() - 1e-12]
    return int(rng.choice(free))


def frozen_copies(config: LearnerConfig, arrays: dict[str, np.ndarray], world: World, hands: int) -> SequenceLearner:
    """``hands`` copies of a learnt learner (its one hand's state repeated), frozen."""
    rngs = [np.random.default_rng(0) for _ in range(hands)]
    learner = config.build(world.input_size, len(world.action_names), rngs)
    learner.load({k: np.repeat(v, hands, axis=0) for k, v in arrays.items()})
    learner.learning = False
    learner.reset_context()
    return learner


def learn_object(
    name: str,
    world: World,
    seed: int,
    config: IdentifyConfig,
    progress: Callable[[int], None] | None = None,
) -> ObjectModel:
    """Explore ``world`` (one hand) with ``config.learner``, then count outcomes on a calibration
    walk with the learner frozen. ``world`` must be made with ``streams(seed).landmarks``'s
    landmarks, as ``learning.explore.new_state`` asks."""
    if world.batch_size != 1:
        raise BadIdentify(f"an object is learnt by one hand, the world has {world.batch_size}")
    explore = ExploreConfig(steps=config.explore_steps, heldout_steps=0, learner=config.learner)
    state = new_state(world, [seed], explore)
    run(state, world, progress=progress)
    return calibrate(name, state.learner.arrays(), world, seed, config)


def calibrate(name: str, arrays: dict[str, np.ndarray], world: World, seed: int, config: IdentifyConfig) -> ObjectModel:
    """The model of a learner learnt on ``world`` (its ``arrays``): its outcome counts on a
    calibration walk of ``config.calibration_steps`` tries with the learner frozen, the hand put
    down afresh every ``config.calibration_restart`` tries and at dead ends."""
    learner = frozen_copies(config.learner, arrays, world, 1)
    rng = np.random.default_rng([seed, 20])
    world.reset("random", [rng])
    n_actions = len(world.action_names)
    index: dict[bytes, int] = {}
    rows: list[tuple[np.ndarray, int, int]] = []
    pattern = learner.initial_pattern()[0]
    ends = DeadEnds(world.action_names, 1, world.input_size)
    hits = HitMap(1, learner.pattern_size, world.surface.n_locations)  # the observer's, for places
    restart = config.calibration_restart
    for t in range(config.calibration_steps):
        if ends.stuck()[0] or (restart and t and t % restart == 0):  # put the hand down elsewhere
            world.reset("random", [rng])
            learner.reset_context()
            pattern = learner.initial_pattern()[0]
            ends.placed(np.ones(1, bool))
        action = untried_choice(ends.tried[0], rng)
        percept = world.step(np.array([action]))
        ends.record(np.array([action]), percept.allowed, percept.x, np.ones(1, bool))
        allowed = bool(percept.allowed[0])
        key = outcome_key(allowed, percept.x[0])
        rows.append((pattern, action, index.setdefault(key, len(index))))
        if allowed:
            pattern, winner = (v[0] for v in learner.step(percept.x))
            hits.add(np.array([winner]), world.locations())
        else:
            learner.refused(np.array([action]), np.array([True]))
    counts = np.zeros((learner.pattern_size, n_actions, len(index)))
    for p, a, o in rows:
        counts[:, a, o] += p
    return ObjectModel(name, arrays, list(index), counts, hits.counts[0].copy())


class Identifier:
    """The belief over a set of object models for a batch of trials (one hand each), updated
    try by try on what the hands feel."""

    def __init__(self, models: Sequence[ObjectModel], config: IdentifyConfig, world: World):
        if not models:
            raise BadIdentify("identification needs at least one object model")
        self.config, self.names = config, [m.name for m in models]
        self.batch = world.batch_size
        vocabulary: dict[bytes, int] = {}
        for m in models:
            for o in m.outcomes:
                vocabulary.setdefault(o, len(vocabulary))
        self.vocabulary = vocabulary
        self.other = len(vocabulary)
        V = len(vocabulary) + 1
        self.tables, marginals, self.learners, self.places = [], [], [], []
        for m in models:
            units, actions, _ = m.counts.shape
            if actions != len(world.action_names):
                raise BadIdentify(f"the model of {m.name!r} has {actions} actions, the hand {len(world.action_names)}")
            full = np.zeros((units, actions, V))
            full[:, :, [vocabulary[o] for o in m.outcomes]] = m.counts
            total = full.sum(axis=0)
            marginal = (total + 1.0 / V) / (total.sum(axis=1, keepdims=True) + 1.0)
            beta = config.smoothing
            self.tables.append((full + beta * marginal) / (full.sum(axis=2, keepdims=True) + beta))
            marginals.append(marginal)
            learner = frozen_copies(config.learner, m.learner_arrays, world, self.batch)
            if learner.pattern_size != units:
                raise BadIdentify(f"the model of {m.name!r} has {units} units, its learner {learner.pattern_size}")
            self.learners.append(learner)
            self.places.append(None if m.hit_map is None else _location_given_unit(m.hit_map))
        self.log_frequencies = np.log(np.stack(marginals))
        """``[objects, actions, V]`` log P_m(o | a): what each action leads to anywhere on each object."""
        self.log_belief = np.zeros((self.batch, len(self.names)))
        """``[B, objects]`` the log-belief, up to a constant per trial."""
        self.patterns = [lr.initial_pattern() for lr in self.learners]
        """Per model, ``[B, units]``: its learner's pattern after what each hand felt."""
        self.reset()

    def place_posterior(self, m: int) -> np.ndarray | None:
        """``[B, locations]`` where model ``m`` has the hand, by its calibration's hit map (None
        without one)."""
        if self.places[m] is None:
            return None
        return self.patterns[m] @ self.places[m]

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Start afresh (all trials, or ``rows``): uniform belief, every learner's way forgotten."""
        rows = np.ones(self.batch, bool) if rows is None else np.asarray(rows, bool)
        self.log_belief[rows] = 0.0
        self.lost(rows)

    def lost(self, rows: np.ndarray) -> None:
        """The hands in ``rows`` were put elsewhere (a dead end): the learners forget their way,
        the belief over objects stays."""
        for i, lr in enumerate(self.learners):
            lr.reset_context(rows)
            self.patterns[i][rows] = lr.initial_pattern()[rows]

    @property
    def belief(self) -> np.ndarray:
        """``[B, objects]`` the posterior over objects."""
        z = self.log_belief - self.log_belief.max(axis=1, keepdims=True)
        p = np.exp(z)
        return p / p.sum(axis=1, keepdims=True)

    def predictions(self) -> np.ndarray:
        """``[objects, B, actions, V]`` each model's outcome distribution for every action: its
        learner's prediction, pooled with the object's outcome frequencies as ``localisation``
        weighs them (a logarithmic pool, normalised)."""
        q = np.stack([np.einsum("bu,uav->bav", p, t) for p, t in zip(self.patterns, self.tables, strict=True)])
        lam = self.config.localisation
        if lam == 1:
            return q
        log_pool = lam * np.log(q) + (1 - lam) * self.log_frequencies[:, None]
        pool = np.exp(log_pool - log_pool.max(axis=-1, keepdims=True))
        return pool / pool.sum(axis=-1, keepdims=True)

    def information(self) -> np.ndarray:
        """``[B, actions]`` the mutual information (nats) of object and outcome for each action."""
        q = self.predictions()
        w = self.belief.T[:, :, None, None]
        mix = (w * q).sum(axis=0)
        h_mix = -(mix * np.log(np.maximum(mix, 1e-300))).sum(axis=-1)
        h_each = -(q * np.log(np.maximum(q, 1e-300))).sum(axis=-1)
        return h_mix - (self.belief.T[:, :, None] * h_each).sum(axis=0)

    def update(self, action: np.ndarray, allowed: np.ndarray, x: np.ndarray, active: np.ndarray) -> None:
        """Bayes' rule on the active trials' outcomes, then the learners step on what moved."""
        rows = np.flatnonzero(active)
        keys = [self.vocabulary.get(outcome_key(bool(allowed[b]), x[b]), self.other) for b in rows]
        lam, tau = self.config.localisation, self.config.evidence
        for i, (p, t) in enumerate(zip(self.patterns, self.tables, strict=True)):
            q = np.einsum("bu,buv->bv", p[rows], t[:, action[rows], :].transpose(1, 0, 2))
            log_q = np.log(q[np.arange(len(rows)), keys])
            if lam < 1:
                log_q = lam * log_q + (1 - lam) * self.log_frequencies[i, action[rows], keys]
            self.log_belief[rows, i] += tau * log_q
        moved = active & allowed
        refused = active & ~allowed
        for i, lr in enumerate(self.learners):
            lr.refused(action, refused)
            if moved.any():
                pattern, _ = lr.step(x, moved)
                self.patterns[i][moved] = pattern[moved]


class Observer(Protocol):
    """Watches one trial of a batch without steering it (``haptics.recording.Recorder``)."""

    hand: int
    """The trial (hand of the batch) watched."""

    def identify_step(self, step: int, belief: np.ndarray, tried: str) -> None: ...


@dataclasses.dataclass
class Trials:
    """A batch of identification trials on one object."""

    belief: np.ndarray
    """``[B, max_steps + 1, objects]`` the belief before the first try and after each (held
    after a trial's end)."""
    decided: np.ndarray
    """``[B]`` the tries each trial took to decide (``max_steps`` when it never did)."""
    answer: np.ndarray
    """``[B]`` the object each trial answered (the most believed at its end)."""
    placements: np.ndarray
    """``[B]`` the times each trial's hand was put down again after its start (dead ends, lifts)."""
    place: np.ndarray | None = None
    """``[B]`` for an observer: whether the answered object's model had the hand where it was at
    the trial's end (P_max's hit, ties in expectation; NaN where that model has no hit map or
    another number of locations). It means something only where the answer is right: the
    world's locations are then the model's."""


def identify(
    world: World, identifier: Identifier, rngs: Sequence[np.random.Generator], observer: Observer | None = None
) -> Trials:
    """Run one trial per hand of ``world`` (each from a random start drawn from its ``rngs``);
    ``observer`` sees every try of its trial, until that trial ends."""
    config, B = identifier.config, world.batch_size
    world.reset("random", rngs)
    identifier.reset()
    belief = np.zeros((B, config.max_steps + 1, len(identifier.names)))
    belief[:, 0] = identifier.belief
    running = np.ones(B, bool)
    decided = np.full(B, config.max_steps)
    placements = np.zeros(B, dtype=np.int64)
    ends = DeadEnds(world.action_names, B, world.input_size)
    lift = config.lift_every
    for t in range(config.max_steps):
        again = running.copy() if lift and t and t % lift == 0 else running & ends.stuck()
        if again.any():
            world.reset("random", rngs, rows=again)
            identifier.lost(again)
            ends.placed(again)
            placements[again] += 1
        score = identifier.information() if config.policy == "active" else None
        action = np.zeros(B, dtype=np.int64)
        for b in np.flatnonzero(running):
            greedy = score is not None and rngs[b].random() >= config.active_random
            action[b] = untried_choice(ends.tried[b], rngs[b], score[b] if greedy else None)
        percept = world.step(action, active=running)
        identifier.update(action, percept.allowed, percept.x, running)
        ends.record(action, percept.allowed, percept.x, running)
        now = identifier.belief
        if observer is not None and running[observer.hand]:
            b = observer.hand
            what = "moved" if percept.allowed[b] else "refused"
            placed = "put down elsewhere, then " if again[b] else ""
            observer.identify_step(t, now[b], f"{placed}{world.action_names[action[b]]}: {what}")
        belief[running, t + 1] = now[running]
        belief[~running, t + 1] = belief[~running, t]
        done = running & (now.max(axis=1) >= config.threshold)
        decided[done] = t + 1
        running &= ~done
        if not running.any():
            belief[:, t + 2 :] = belief[:, t + 1 : t + 2]
            break
    answer = belief[:, -1].argmax(axis=1)
    place = _places(world, identifier, answer)
    return Trials(belief=belief, decided=decided, answer=answer, placements=placements, place=place)


def _places(world: World, identifier: Identifier, answer: np.ndarray) -> np.ndarray | None:
    """The observer's score of where each trial's answered model has the hand (``Trials.place``)."""
    place = np.full(world.batch_size, np.nan)
    actual = world.locations()
    for m in np.unique(answer):
        posterior = identifier.place_posterior(int(m))
        rows = answer == m
        if posterior is not None and posterior.shape[1] == world.surface.n_locations:
            place[rows] = top_h_hit(posterior[rows], actual[rows], 1)
    return place
