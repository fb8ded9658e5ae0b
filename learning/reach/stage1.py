"""Stage 1 of Algorithm 1 (representation learning) and its end: epochs of exploration from the
RL start that train the learner and the generator, then both frozen."""

from __future__ import annotations

import numpy as np
import torch

from haptics.interface import World
from learning.explore import sample_untried
from learning.learners import FrozenMSOM, MergeSOM
from learning.learners.frozen import FrozenLearner
from learning.networks import BatchedMLP
from learning.reach.config import NET_DTYPE
from learning.reach.planner import plan_tables
from learning.reach.state import ReachState


def end_epochs(state: ReachState, world: World, at_goal: np.ndarray, active: np.ndarray) -> np.ndarray | None:
    """Record and restart the epochs of active hands that reached the goal or ran out of attempts."""
    end = active & (at_goal | (state.attempts >= state.config.max_attempts))
    if not end.any():
        return None
    rows = np.flatnonzero(end)
    state.history_attempts[rows, state.epoch[rows]] = state.attempts[rows]
    state.history_reward[rows, state.epoch[rows]] = state.reward[rows]
    state.epoch[rows] += 1
    state.attempts[rows] = 0
    state.reward[rows] = 0
    state.tried[rows] = False
    state.pattern[rows] = 1.0 / state.pattern.shape[1]
    state.learner.reset_context(end)
    world.reset("rl", rows=end)
    return end


def at_start(state: ReachState) -> np.ndarray:
    """``[B]`` true for hands that have not moved yet this epoch: every try so far was refused, and
    none repeated (``tried`` is cleared at each move, so after one it holds fewer than the tries)."""
    return state.attempts == state.tried.sum(axis=1)


def rewards(world: World, goal: int, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    at_goal = active & (world.locations() == goal)
    return at_goal, np.where(at_goal, 1, -1)


def stage1_step(state: ReachState, world: World, goal: int) -> None:
    """One attempt of every hand still in stage 1: exploration that trains learner and generator."""
    active = state.epoch < state.config.representation_epochs
    fresh = at_start(state)
    gen, learner = state.generator, state.learner
    hidden, probs = gen.forward(state.pattern)
    action = sample_untried(probs.numpy(), state.tried, active, state.rngs_explore)
    percept = world.step(action, active=active)
    gen.train(state.pattern, hidden, probs, action, percept.allowed, active)
    learner.refused(action, active & ~percept.allowed)
    state.tried[active, action[active]] = True
    allowed = percept.allowed
    if allowed.any():
        pattern, _ = learner.step(percept.x, active=allowed)
        state.pattern[allowed] = pattern[allowed]
        state.tried[allowed] = False
        state.felt_steps[allowed] += 1
        first = np.flatnonzero(allowed & fresh)
        state.first_step[first, state.epoch[first]] = state.felt_steps[first] - 1
    state.attempts[active] += 1
    at_goal, r = rewards(world, goal, active)
    felt = np.flatnonzero(at_goal)
    state.goal_step[felt, state.epoch[felt]] = state.felt_steps[felt] - 1
    state.reward[active] += r[active]
    end_epochs(state, world, at_goal, active)


def freeze(state: ReachState) -> None:
    """End of stage 1: learner and generator stop learning (Algorithm 1, line 3); in the
    ``plan`` mode the planner reads the learner's automaton (``learning.reach.planner``).

    From here on a frozen MSOM answers from a cache (``FrozenMSOM``), which also keeps the
    frozen generator's output for each pattern it has seen.
    """
    state.learner.learning = False
    state.generator.learning = False
    if state.config.mode == "plan":
        cap = state.config.max_attempts
        state.plan, state.plan_start = plan_tables(
            state.learner, state.goal_step, state.first_step, state.tried.shape[1], cap
        )
    build_frozen(state)


def build_frozen(state: ReachState) -> None:
    """The frozen learner (a cache for the MSOM) and the frozen generator's output at each hand's epoch start."""
    gen = state.generator.net
    gen32 = BatchedMLP(gen.sizes, [0] * gen.batch_size, dtype=NET_DTYPE)
    gen32.load({k: v.numpy() for k, v in gen.tensors().items()})
    state.generator32 = gen32

    def generator_output(rows: np.ndarray, patterns: np.ndarray) -> np.ndarray:
        sub = BatchedMLP.__new__(BatchedMLP)
        sub.sizes, sub.dtype = gen32.sizes, gen32.dtype
        sub.w1, sub.b1, sub.w2, sub.b2 = gen32.w1[rows], gen32.b1[rows], gen32.w2[rows], gen32.b2[rows]
        return torch.sigmoid(sub.forward(torch.from_numpy(patterns).to(NET_DTYPE))[1]).numpy()

    if isinstance(state.learner, MergeSOM):
        state.cache = FrozenMSOM(state.learner, generator_output, gen.sizes[2], dtype=np.float32)
    else:
        state.cache = FrozenLearner(state.learner, generator_output)
    rows = np.arange(state.learner.batch_size)
    state.start_g = generator_output(rows, state.learner.initial_pattern())
    state.g = state.start_g.copy()  # every hand is at an epoch start when stage 1 ends
    state.frozen = True
