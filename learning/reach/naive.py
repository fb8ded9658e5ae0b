"""Stage 2 written the plain way: the reference the batched and compiled paths are held to."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from haptics.interface import World
from learning.learners import MergeSOM
from learning.networks import BatchedMLP
from learning.reach.config import NET_DTYPE
from learning.reach.stage2 import policy, sample
from learning.reach.state import ReachResult, ReachState


def _module(net: BatchedMLP, b: int, squash: bool = False) -> torch.nn.Module:
    """Network ``b`` of a batch as an ordinary ``torch.nn`` module (same weights, same precision)."""
    n, h, o = net.sizes
    layers = [torch.nn.Linear(n, h), torch.nn.Tanh(), torch.nn.Linear(h, o)]
    module = torch.nn.Sequential(*layers, *([torch.nn.Sigmoid()] if squash else [])).to(net.dtype)
    with torch.no_grad():
        layers[0].weight.copy_(net.w1[b].T)
        layers[0].bias.copy_(net.b1[b])
        layers[2].weight.copy_(net.w2[b].T)
        layers[2].bias.copy_(net.b2[b])
    return module


def run_naive(state: ReachState, worlds: Sequence[World]) -> ReachResult:
    """Stage 2 written the plain way, as the reference for the batched fast path.

    One seed at a time, one attempt at a time: ``torch.nn`` modules, autograd and ``SGD``
    optimisers, the MSOM's own equations (no cache). ``state`` must be frozen, every hand at
    an epoch start; ``worlds[b]`` is a one-hand world with hand ``b``'s landmarks.
    """
    cfg = state.config
    lr_actor, lr_critic = cfg.learning_rates
    gen = state.generator.net
    gen32 = BatchedMLP(gen.sizes, [0] * gen.batch_size, dtype=NET_DTYPE)
    gen32.load({k: v.numpy() for k, v in gen.tensors().items()})
    attempts_out, reward_out = state.history_attempts.copy(), state.history_reward.copy()
    for b, world in enumerate(worlds):
        actor, critic, generator = _module(state.actor, b), _module(state.critic, b), _module(gen32, b, squash=True)
        opt_actor = torch.optim.SGD(actor.parameters(), lr=lr_actor)
        opt_critic = torch.optim.SGD(critic.parameters(), lr=lr_critic)
        msom = MergeSOM(state.learner.config, state.learner.w.shape[2], [np.random.default_rng(0)])
        msom.w[0], msom.c[0], msom.learning = state.learner.w[b], state.learner.c[b], False
        rng, goal = state.rngs_rl[b], world.goal()
        for epoch in range(int(state.epoch[b]), cfg.epochs):
            world.reset("rl")
            msom.reset_context()
            s = msom.initial_pattern()[0]
            attempts = total = 0
            while True:
                s_t = torch.from_numpy(s.astype(np.float32))
                z = actor(s_t)
                with torch.no_grad():
                    g = generator(s_t)
                probs = policy(z.detach(), g, cfg.mode)
                a = int(sample(probs.numpy()[None].astype(np.float64), np.array([rng.random()]))[0])
                percept = world.step(np.array([a]))
                s_next = msom.step(percept.x)[0][0] if percept.allowed[0] else s
                terminal = bool(world.locations()[0] == goal)
                r = 1.0 if terminal else -1.0
                v = critic(s_t)[0]
                with torch.no_grad():
                    v_next = critic(torch.from_numpy(s_next.astype(np.float32)))[0]
                delta = (r - v if terminal else r + cfg.gamma * v_next - v).detach()
                opt_critic.zero_grad()
                (-delta * v).backward()  # ascent on delta * v: w += lr delta grad v
                opt_critic.step()
                if cfg.mode == "improved":
                    log_pi = torch.log(policy(z, g, cfg.mode)[a])
                else:
                    log_pi = torch.log_softmax(z, dim=-1)[a]
                opt_actor.zero_grad()
                (-delta * log_pi).backward()
                opt_actor.step()
                attempts += 1
                total += int(r)
                s = s_next
                if terminal or attempts >= cfg.max_attempts:
                    break
            attempts_out[b, epoch], reward_out[b, epoch] = attempts, total
    return ReachResult(state.seeds, cfg, attempts_out, reward_out)
