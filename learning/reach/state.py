"""The state of a goal-oriented run: everything it needs to go on (what a checkpoint saves)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from haptics.interface import World
from learning.generator import ActionGenerator
from learning.learners import FrozenMSOM, SequenceLearner
from learning.learners.frozen import FrozenLearner
from learning.networks import BatchedMLP
from learning.reach.config import NET_DTYPE, ReachConfig
from learning.seeding import streams


class Uniforms:
    """Each hand's uniform draws, taken from its generator in blocks (the same numbers, in the
    same order, as one ``random()`` call at a time; far fewer calls)."""

    def __init__(self, rngs: Sequence[np.random.Generator], block: int = 1024):
        self.rngs = list(rngs)
        self.buffer = np.zeros((len(rngs), block))
        self.position = np.full(len(rngs), block, dtype=np.int64)  # empty: the next draw refills

    def refill(self, b: int) -> None:
        """Hand ``b``'s next block of draws."""
        self.buffer[b] = self.rngs[b].random(self.buffer.shape[1])
        self.position[b] = 0

    def draw(self, rows: np.ndarray) -> np.ndarray:
        """One draw for each hand in ``rows`` (bool ``[B]``); 0 for the others."""
        block = self.buffer.shape[1]
        for b in np.flatnonzero(rows & (self.position >= block)).tolist():
            self.refill(b)
        out = np.zeros(len(self.rngs))
        idx = np.flatnonzero(rows)
        out[idx] = self.buffer[idx, self.position[idx]]
        self.position[idx] += 1
        return out


@dataclasses.dataclass
class ReachState:
    """Everything a run needs to go on: learners, per-hand counters, results so far."""

    config: ReachConfig
    seeds: list[int]
    learner: SequenceLearner
    """The sequence learner (the MSOM unless ``config.learner`` says otherwise)."""
    generator: ActionGenerator
    actor: BatchedMLP
    critic: BatchedMLP
    rngs_explore: list[np.random.Generator]
    rngs_rl: list[np.random.Generator]
    pattern: np.ndarray
    """``[B, n^2]`` the current s_r of each hand."""
    epoch: np.ndarray
    """``[B]`` each hand's current epoch (0-based); ``epochs`` when it has finished."""
    attempts: np.ndarray
    """``[B]`` attempts so far in the current epoch."""
    reward: np.ndarray
    """``[B]`` reward so far in the current epoch."""
    tried: np.ndarray
    """``[B, A]`` actions tried since the last allowed one (stage 1 only)."""
    history_attempts: np.ndarray
    """``[B, epochs]`` attempts of each finished epoch."""
    history_reward: np.ndarray
    """``[B, epochs]`` reward of each finished epoch."""
    felt_steps: np.ndarray | None = None
    """``[B]`` steps the learner has been shown (allowed attempts) in stage 1."""
    goal_step: np.ndarray | None = None
    """``[B, representation_epochs]`` the learner's step at which each stage-1 epoch felt the
    goal (the reward), -1 where it did not: what the planner learns the goal from."""
    first_step: np.ndarray | None = None
    """``[B, representation_epochs]`` the learner's step of each stage-1 epoch's first move from
    the RL start, -1 where it made none."""
    frozen: bool = False
    cache: FrozenMSOM | FrozenLearner | None = None
    """Stage 2: the frozen learner (and generator): the MSOM as a cache, any other computed."""
    g: np.ndarray | None = None
    """Stage 2: ``[B, A]`` the frozen generator's output for each hand's current pattern."""
    start_g: np.ndarray | None = None
    """Stage 2: ``[B, A]`` its output for the pattern an epoch starts from."""
    uniforms: Uniforms | None = None
    """Stage 2: the draws that sample actions, from ``rngs_rl``."""
    generator32: BatchedMLP | None = None
    """Stage 2: the frozen generator in the networks' precision."""
    plan: np.ndarray | None = None
    """Stage 2 of the ``plan`` mode: ``[B, A, n]`` expected attempts to the goal per action and
    unit (``learning.reach.planner``)."""
    plan_start: np.ndarray | None = None
    """Stage 2 of the ``plan`` mode: ``[B, A]`` the same at the RL start, before the first move."""


def new_state(world: World, seeds: Sequence[int], config: ReachConfig) -> ReachState:
    rng = [streams(int(s)) for s in seeds]
    n_a, batch = len(world.action_names), world.batch_size
    learner = config.learner.build(world.input_size, n_a, [r.msom for r in rng])
    n = learner.pattern_size
    net_seeds = [r.network_seed for r in rng]
    return ReachState(
        config=config,
        seeds=[int(s) for s in seeds],
        learner=learner,
        generator=ActionGenerator(config.generator, n, n_a, [r.generator_seed for r in rng]),
        actor=BatchedMLP((n, config.hidden, n_a), net_seeds, dtype=NET_DTYPE),
        critic=BatchedMLP((n, config.hidden, 1), [s + 1 for s in net_seeds], dtype=NET_DTYPE),
        rngs_explore=[r.actions for r in rng],
        rngs_rl=[r.rl for r in rng],  # the same generators as ``uniforms`` draws from
        pattern=learner.initial_pattern(),
        epoch=np.zeros(batch, dtype=np.int64),
        attempts=np.zeros(batch, dtype=np.int64),
        reward=np.zeros(batch, dtype=np.int64),
        tried=np.zeros((batch, n_a), bool),
        history_attempts=np.zeros((batch, config.epochs), dtype=np.int32),
        history_reward=np.zeros((batch, config.epochs), dtype=np.int32),
        uniforms=Uniforms([r.rl for r in rng]),
        felt_steps=np.zeros(batch, dtype=np.int64),
        goal_step=np.full((batch, config.representation_epochs), -1, dtype=np.int64),
        first_step=np.full((batch, config.representation_epochs), -1, dtype=np.int64),
    )


@dataclasses.dataclass
class ReachResult:
    seeds: list[int]
    config: ReachConfig
    attempts: np.ndarray
    """``[B, epochs]`` attempts per epoch of each seed."""
    reward: np.ndarray
    """``[B, epochs]`` reward per epoch of each seed."""
