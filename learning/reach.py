"""Goal-oriented learning (section 5, Algorithm 1): an actor-critic on the frozen MSOM pattern.

Stage 1 (the first ``representation_epochs`` epochs) is exploration as in section 2.3, from
the RL start, each epoch ending at the goal or after ``max_attempts`` attempts. Then MSOM and
generator freeze, and an actor and a critic learn by one-step TD on the MSOM pattern s_r(t).
Every seed runs its own epochs; the seeds are one batch, so a hand that ends an epoch starts
its next one at once while the others go on. Everything a run needs to continue lives in
``ReachState``, which is what a checkpoint saves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
import torch

from haptics.world import World
from learning import fused
from learning.clone import CloneConfig
from learning.explore import Progress, sample_untried
from learning.generator import ActionGenerator, GeneratorConfig
from learning.hopfield import HopfieldConfig
from learning.learner import LEARNERS, SequenceLearner, make_learner
from learning.mlp import BatchedMLP
from learning.msom import FrozenMSOM, MergeSOM, MSOMConfig
from learning.seeding import streams

MODES = ("paper", "paper-literal", "improved")
"""Behaviour policies: ``paper`` softmax(z * g) with z the actor's logits and g the generator's
probabilities (MODEL.md section 7); ``paper-literal`` softmax(softmax(z) * g), the printed
formula read as two probability vectors; ``improved`` softmax(z + log g), the generator as a
log-prior, with an on-policy gradient and larger learning rates."""

LEARNING_RATES = {"paper": (1e-5, 1e-4), "paper-literal": (1e-5, 1e-4), "improved": (1e-3, 1e-3)}
"""(actor, critic) learning rates of each mode: the paper's, and those of the improved mode."""


NET_DTYPE = torch.float32
"""Precision of actor and critic: float32 runs the batched products about 4 times faster than
float64 here, and a step of 1e-5 on weights of order 0.1 is still resolved (eps 1.2e-7)."""


class BadReachConfig(ValueError):
    """A goal-oriented run that cannot be run (unknown mode, no epochs...)."""


@dataclasses.dataclass(frozen=True)
class ReachConfig:
    """A goal-oriented run; defaults are recorded in docs/decisions.md."""

    epochs: int = 50_000
    """Epochs in all, the representation epochs included (the paper: 5 x 10^4)."""
    representation_epochs: int = 50
    """Stage 1: epochs of exploration that train MSOM and generator (the paper: 50)."""
    max_attempts: int = 100
    """Attempts, allowed or not, after which an epoch ends without the goal (the paper: 100)."""
    mode: str = "paper"
    """One of ``MODES``."""
    gamma: float = 0.95
    """TD discount factor."""
    actor_lr: float | None = None
    """Actor step size; None: the mode's (``LEARNING_RATES``)."""
    critic_lr: float | None = None
    """Critic step size; None: the mode's."""
    hidden: int = 100
    """Hidden units of actor and critic (the paper: 100-100-A and 100-100-1)."""
    msom: MSOMConfig = dataclasses.field(default_factory=lambda: MSOMConfig(decay_steps=2_500))
    """The MSOM; its schedule decays over about the executed steps of stage 1."""
    generator: GeneratorConfig = dataclasses.field(default_factory=GeneratorConfig)
    learner: str = "msom"
    """The sequence learner (``learning.learner.LEARNERS``); stage 2 runs compiled for the MSOM only."""
    hopfield: HopfieldConfig = dataclasses.field(default_factory=HopfieldConfig)
    clone: CloneConfig = dataclasses.field(default_factory=CloneConfig)

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise BadReachConfig(f"unknown learner {self.learner!r}; learners are {', '.join(LEARNERS)}")
        if self.mode not in MODES:
            raise BadReachConfig(f"unknown mode {self.mode!r}; modes are {', '.join(MODES)}")
        if self.epochs < 1:
            raise BadReachConfig(f"epochs must be at least 1, got {self.epochs}")
        if not 0 <= self.representation_epochs <= self.epochs:
            raise BadReachConfig(
                f"representation epochs ({self.representation_epochs}) must lie in 0..epochs ({self.epochs})"
            )
        if self.max_attempts < 1:
            raise BadReachConfig(f"max_attempts must be at least 1, got {self.max_attempts}")
        if not 0.0 <= self.gamma <= 1.0:
            raise BadReachConfig(f"gamma must lie in [0, 1], got {self.gamma}")

    @property
    def learning_rates(self) -> tuple[float, float]:
        actor, critic = LEARNING_RATES[self.mode]
        return (self.actor_lr or actor, self.critic_lr or critic)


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
    msom: SequenceLearner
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
    frozen: bool = False
    cache: FrozenMSOM | None = None
    """Stage 2: the frozen MSOM (and generator) as a cache."""
    g: np.ndarray | None = None
    """Stage 2: ``[B, A]`` the frozen generator's output for each hand's current pattern."""
    start_g: np.ndarray | None = None
    """Stage 2: ``[B, A]`` its output for the pattern an epoch starts from."""
    uniforms: Uniforms | None = None
    """Stage 2: the draws that sample actions, from ``rngs_rl``."""
    generator32: BatchedMLP | None = None
    """Stage 2: the frozen generator in the networks' precision."""


def new_state(world: World, seeds: Sequence[int], config: ReachConfig) -> ReachState:
    rng = [streams(int(s)) for s in seeds]
    n_a, batch = len(world.action_names), world.batch_size
    msom = make_learner(
        config.learner, config.msom, config.hopfield, world.input_size, n_a, [r.msom for r in rng], config.clone
    )
    n = msom.pattern_size
    net_seeds = [r.network_seed for r in rng]
    return ReachState(
        config=config,
        seeds=[int(s) for s in seeds],
        msom=msom,
        generator=ActionGenerator(config.generator, n, n_a, [r.generator_seed for r in rng]),
        actor=BatchedMLP((n, config.hidden, n_a), net_seeds, dtype=NET_DTYPE),
        critic=BatchedMLP((n, config.hidden, 1), [s + 1 for s in net_seeds], dtype=NET_DTYPE),
        rngs_explore=[r.actions for r in rng],
        rngs_rl=[r.rl for r in rng],  # the same generators as ``uniforms`` draws from
        pattern=msom.initial_pattern(),
        epoch=np.zeros(batch, dtype=np.int64),
        attempts=np.zeros(batch, dtype=np.int64),
        reward=np.zeros(batch, dtype=np.int64),
        tried=np.zeros((batch, n_a), bool),
        history_attempts=np.zeros((batch, config.epochs), dtype=np.int32),
        history_reward=np.zeros((batch, config.epochs), dtype=np.int32),
        uniforms=Uniforms([r.rl for r in rng]),
    )


def policy(z: torch.Tensor, g: torch.Tensor, mode: str) -> torch.Tensor:
    """The behaviour policy of ``mode`` from actor logits ``z`` and generator probabilities ``g``."""
    if mode == "paper":
        return torch.softmax(z * g, dim=-1)
    if mode == "paper-literal":
        return torch.softmax(torch.softmax(z, dim=-1) * g, dim=-1)
    return torch.softmax(z + torch.log(g.clamp_min(1e-12)), dim=-1)


def _end_epochs(state: ReachState, world: World, at_goal: np.ndarray, active: np.ndarray) -> np.ndarray | None:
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
    state.msom.reset_context(end)
    world.reset("rl", rows=end)
    return end


def _rewards(world: World, goal: int, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    at_goal = active & (world.locations() == goal)
    return at_goal, np.where(at_goal, 1, -1)


def stage1_step(state: ReachState, world: World, goal: int) -> None:
    """One attempt of every hand still in stage 1: exploration that trains MSOM and generator."""
    active = state.epoch < state.config.representation_epochs
    gen, msom = state.generator, state.msom
    hidden, probs = gen.forward(state.pattern)
    action = sample_untried(probs.numpy(), state.tried, active, state.rngs_explore)
    percept = world.step(action, active=active)
    gen.train(state.pattern, hidden, probs, action, percept.allowed, active)
    state.tried[active, action[active]] = True
    allowed = percept.allowed
    if allowed.any():
        pattern, _ = msom.step(percept.x, active=allowed)
        state.pattern[allowed] = pattern[allowed]
        state.tried[allowed] = False
    state.attempts[active] += 1
    at_goal, r = _rewards(world, goal, active)
    state.reward[active] += r[active]
    _end_epochs(state, world, at_goal, active)


def freeze(state: ReachState) -> None:
    """End of stage 1: MSOM and generator stop learning (Algorithm 1, line 3).

    From here on the frozen MSOM answers from a cache (``FrozenMSOM``), which also keeps the
    frozen generator's output for each pattern it has seen.
    """
    state.msom.learning = False
    state.generator.learning = False
    build_frozen(state)


def build_frozen(state: ReachState) -> None:
    """The frozen MSOM's cache and the frozen generator's output at each hand's epoch start."""
    gen = state.generator.net
    gen32 = BatchedMLP(gen.sizes, [0] * gen.batch_size, dtype=NET_DTYPE)
    gen32.load({k: v.numpy() for k, v in gen.tensors().items()})
    state.generator32 = gen32

    def generator_output(rows: np.ndarray, patterns: np.ndarray) -> np.ndarray:
        sub = BatchedMLP.__new__(BatchedMLP)
        sub.sizes, sub.dtype = gen32.sizes, gen32.dtype
        sub.w1, sub.b1, sub.w2, sub.b2 = gen32.w1[rows], gen32.b1[rows], gen32.w2[rows], gen32.b2[rows]
        return torch.sigmoid(sub.forward(torch.from_numpy(patterns).to(NET_DTYPE))[1]).numpy()

    if isinstance(state.msom, MergeSOM):
        state.cache = FrozenMSOM(state.msom, generator_output, gen.sizes[2], dtype=np.float32)
    else:
        state.cache = FrozenLearner(state.msom, generator_output)
    rows = np.arange(state.msom.batch_size)
    state.start_g = generator_output(rows, state.msom.initial_pattern())
    state.g = state.start_g.copy()  # every hand is at an epoch start when stage 1 ends
    state.frozen = True


class FrozenLearner:
    """A frozen learner other than the MSOM, with ``FrozenMSOM``'s interface and no cache: its
    next pattern depends on its whole activity, not on a previous winner, so it is computed."""

    def __init__(self, learner: SequenceLearner, extra):
        self.learner = learner
        self._extra = extra
        self.previous = np.full(learner.batch_size, -1, dtype=np.int64)
        """Each hand's previous winner (kept for checkpoints; the learner holds its own state)."""

    def reset(self, rows: np.ndarray) -> None:
        self.previous[rows] = -1
        self.learner.reset_context(rows)

    def step(self, x: np.ndarray, rows: np.ndarray):
        idx = np.flatnonzero(rows)
        patterns, winners = self.learner.step(x, active=rows)
        self.previous[idx] = winners[idx]
        return idx, patterns[idx].astype(np.float32), winners[idx], self._extra(idx, patterns[idx].astype(np.float32))


def td_error(r: torch.Tensor, v_now: torch.Tensor, v_next: torch.Tensor, terminal: torch.Tensor, gamma: float):
    """Algorithm 1, line 19: r - v(s) at a terminal state, else r + gamma v(s') - v(s)."""
    return torch.where(terminal, r - v_now, r + gamma * v_next - v_now)


def _sample(probs: np.ndarray, u: np.ndarray) -> np.ndarray:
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
    action = _sample(probs.numpy().astype(np.float64), u)
    percept = world.step(action, active=active)
    following, g_next = state.pattern.copy(), state.g.copy()
    if percept.allowed.any():
        idx, patterns, _, gs = state.cache.step(percept.x, percept.allowed)
        following[idx], g_next[idx] = patterns, gs
    at_goal, r = _rewards(world, goal, active)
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
    ended = _end_epochs(state, world, at_goal, active)
    if ended is not None:
        state.cache.reset(ended)
        state.g[ended] = state.start_g[ended]


@dataclasses.dataclass
class ReachResult:
    seeds: list[int]
    config: ReachConfig
    attempts: np.ndarray
    """``[B, epochs]`` attempts per epoch of each seed."""
    reward: np.ndarray
    """``[B, epochs]`` reward per epoch of each seed."""


def run(
    state: ReachState,
    world: World,
    progress: Progress | None = None,
    checkpoint: Callable[[ReachState], None] | None = None,
    stop: Callable[[], bool] | None = None,
    compiled: bool | None = None,
) -> ReachResult:
    """Run ``state`` to the end; ``checkpoint(state)`` is offered a save after every step,
    and ``stop()`` true ends the run early (the state is then mid-run, ready to save).

    Stage 2 runs as the compiled loop of ``learning.fused`` where the world is a table and a
    C compiler exists (``compiled=None``), or as the batched torch step (``compiled=False``).
    """
    goal, cfg = world.goal(), state.config
    done_before = int(np.minimum(state.epoch, cfg.epochs).sum())
    while True:
        if not state.frozen:
            if (state.epoch < cfg.representation_epochs).any():
                stage1_step(state, world, goal)
            else:
                freeze(state)
                continue
        elif (state.epoch < cfg.epochs).any():
            if compiled is not False and fused.usable(world) and isinstance(state.msom, MergeSOM):
                fused.run_stage2(state, world, goal, progress=progress, checkpoint=checkpoint, stop=stop)
                break
            if compiled:
                raise RuntimeError(
                    "the compiled stage-2 loop cannot run here (not a table world, not the MSOM, or no compiler)"
                )
            stage2_step(state, world, goal)
        else:
            break
        if progress is not None:
            done = int(np.minimum(state.epoch, cfg.epochs).sum())
            if done > done_before:
                progress(done - done_before)
                done_before = done
        if checkpoint is not None:
            checkpoint(state)
        if stop is not None and stop():
            break
    return ReachResult(state.seeds, cfg, state.history_attempts.copy(), state.history_reward.copy())


def reach(
    make_world: Callable[[list[np.random.Generator]], World],
    seeds: Sequence[int],
    config: ReachConfig,
    progress: Progress | None = None,
) -> ReachResult:
    """Goal-oriented learning with one hand per seed, from the RL start, to the end."""
    world = make_world([streams(int(s)).landmarks for s in seeds])
    world.reset("rl")
    return run(new_state(world, seeds, config), world, progress)


def random_walk_with_memory(
    make_world: Callable[[int], World], seeds: Sequence[int], epochs: int, max_attempts: int, chunk: int = 500
) -> tuple[np.ndarray, np.ndarray]:
    """The baseline of section 5.3: attempts and reward per epoch, ``[B, epochs]`` each.

    Each epoch is a walk of uniformly random actions (every attempt counts, allowed or not)
    from the RL start until the goal or ``max_attempts``. The agent remembers its shortest
    walk so far and follows it whenever the new walk is longer, so its steps never increase.
    ``make_world(n)`` gives ``n`` hands; ``chunk`` epochs of every seed are walked at once.
    """
    rngs = [streams(int(s)).baseline for s in seeds]
    batch = len(seeds)
    walked = np.full((batch, epochs), max_attempts, dtype=np.int64)
    reached = np.zeros((batch, epochs), bool)
    for first in range(0, epochs, chunk):
        n = min(chunk, epochs - first)
        world = make_world(batch * n)
        world.reset("rl")
        goal = world.goal()
        n_actions = len(world.action_names)
        acts = np.stack([rng.integers(n_actions, size=(n, max_attempts)) for rng in rngs]).reshape(
            batch * n, max_attempts
        )
        steps = np.full(batch * n, max_attempts, dtype=np.int64)
        done = np.zeros(batch * n, bool)
        for t in range(max_attempts):
            world.step(acts[:, t], active=~done)
            hit = ~done & (world.locations() == goal)
            steps[hit] = t + 1
            done |= hit
            if done.all():
                break
        walked[:, first : first + n] = steps.reshape(batch, n)
        reached[:, first : first + n] = done.reshape(batch, n)
    best = np.minimum.accumulate(np.where(reached, walked, max_attempts + 1), axis=1)
    ever = np.logical_or.accumulate(reached, axis=1)
    attempts = np.where(ever, best, max_attempts)
    reward = np.where(ever, 2 - attempts, -max_attempts)  # +1 at the goal, -1 for each other attempt
    return attempts.astype(np.int32), reward.astype(np.int32)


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
        msom = MergeSOM(state.msom.config, state.msom.w.shape[2], [np.random.default_rng(0)])
        msom.w[0], msom.c[0], msom.learning = state.msom.w[b], state.msom.c[b], False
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
                a = int(_sample(probs.numpy()[None].astype(np.float64), np.array([rng.random()]))[0])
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
