"""Stage 2 of Algorithm 1 (docs/model.md section 7), batched: an actor and a critic learn by
one-step TD on the frozen learner's pattern s_r(t), through the behaviour policy of the mode."""

from __future__ import annotations

import numpy as np
import torch

from haptics.interface import World
from learning.reach.stage1 import at_start, end_epochs, rewards
from learning.reach.state import ReachState


def policy(z: torch.Tensor, g: torch.Tensor, mode: str) -> torch.Tensor:
    """The behaviour policy of ``mode`` from actor logits ``z`` and generator probabilities ``g``."""
    if mode == "paper":
        return torch.softmax(z * g, dim=-1)
    if mode == "paper-literal":
        return torch.softmax(torch.softmax(z, dim=-1) * g, dim=-1)
    return torch.softmax(z + torch.log(g.clamp_min(1e-12)), dim=-1)


def td_error(r: torch.Tensor, v_now: torch.Tensor, v_next: torch.Tensor, terminal: torch.Tensor, gamma: float):
    """Algorithm 1, line 19: r - v(s) at a terminal state, else r + gamma v(s') - v(s)."""
    return torch.where(terminal, r - v_now, r + gamma * v_next - v_now)


def sample(probs: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Index of the first action whose cumulative probability exceeds ``u`` (one per row)."""
    return np.minimum((np.cumsum(probs, axis=1) <= (u * probs.sum(axis=1))[:, None]).sum(axis=1), probs.shape[1] - 1)


def stage2_step(state: ReachState, world: World, goal: int) -> None:
    """One attempt of every hand in stage 2: Algorithm 1, lines 7 to 27, batched."""
    cfg = state.config
    active = (state.epoch >= cfg.representation_epochs) & (state.epoch < cfg.epochs)
    lr_actor, lr_critic = cfg.learning_rates
    s = torch.from_numpy(state.pattern.astype(np.float32))
    h_actor, z = state.actor.forward(s)
    probs = policy(z, torch.from_numpy(state.g), cfg.mode)
    u = state.uniforms.draw(active)
    action = sample(probs.numpy().astype(np.float64), u)
    percept = world.step(action, active=active)
    following, g_next = state.pattern.copy(), state.g.copy()
    if percept.allowed.any():
        idx, patterns, _, gs = state.cache.step(percept.x, percept.allowed)
        following[idx], g_next[idx] = patterns, gs
    at_goal, r = rewards(world, goal, active)
    h_critic, v = state.critic.forward(torch.stack([s, torch.from_numpy(following.astype(np.float32))], dim=1))
    v_now, v_next = v[:, 0, 0], v[:, 1, 0]
    delta = td_error(torch.from_numpy(r.astype(np.float32)), v_now, v_next, torch.from_numpy(at_goal), cfg.gamma)
    delta = delta * torch.from_numpy(active.astype(np.float32))
    state.critic.ascend(s, h_critic[:, 0], delta[:, None], lr_critic)  # line 21
    onehot = torch.zeros_like(z)
    onehot[torch.arange(len(action)), torch.from_numpy(action)] = 1.0
    # Line 22: the gradient of ln pi(a | s, theta); paper modes take pi = softmax(z), the
    # improved mode the behaviour policy itself (log g does not depend on theta).
    score = onehot - (probs if cfg.mode == "improved" else torch.softmax(z, dim=-1))
    state.actor.ascend(s, h_actor, delta[:, None] * score, lr_actor)
    state.pattern, state.g = following, g_next
    state.attempts[active] += 1
    state.reward[active] += r[active]
    ended = end_epochs(state, world, at_goal, active)
    if ended is not None:
        state.cache.reset(ended)
        state.g[ended] = state.start_g[ended]


def plan_step(state: ReachState, world: World, goal: int) -> None:
    """One attempt of every hand in stage 2 of the ``plan`` mode: the untried action with the
    fewest expected attempts to the goal under the learner's belief (``learning.reach.planner``)."""
    cfg = state.config
    active = (state.epoch >= cfg.representation_epochs) & (state.epoch < cfg.epochs)
    cost = np.einsum("bu,bau->ba", state.pattern, state.plan)
    start = at_start(state)
    cost[start] = state.plan_start[start]
    cost[state.tried] = np.inf
    best = cost <= cost.min(axis=1, keepdims=True) + 1e-9  # all tried: all alike
    action = sample(best.astype(np.float64), state.uniforms.draw(active))
    percept = world.step(action, active=active)
    state.tried[active, action[active]] = True
    if percept.allowed.any():
        idx, patterns, _, _ = state.cache.step(percept.x, percept.allowed)
        state.pattern[idx] = patterns
        state.tried[idx] = False
    at_goal, r = rewards(world, goal, active)
    state.attempts[active] += 1
    state.reward[active] += r[active]
    ended = end_epochs(state, world, at_goal, active)
    if ended is not None:
        state.cache.reset(ended)
