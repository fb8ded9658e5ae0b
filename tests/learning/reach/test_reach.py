"""Goal-oriented learning: TD steps by hand, the baseline's memory, caps, freezing, the fast
path against the plain autograd loop, reproducibility and resuming."""

import copy
import dataclasses
import math

import numpy as np
import pytest
import torch

from haptics.interface import Percept
from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning import checkpoint as ckpt
from learning.learners.clone import CloneConfig, CloneHMM
from learning.learners.fold import FoldConfig
from learning.learners.hopfield import HopfieldSequence
from learning.networks import BatchedMLP
from learning.reach import (
    BadReachConfig,
    ReachConfig,
    freeze,
    new_state,
    random_walk_with_memory,
    reach,
    reach_learner,
    run,
    run_naive,
    stage1_step,
    td_error,
)
from learning.reach import compiled as fused
from learning.seeding import streams
from studies.checkpoints import Checkpoint

CUBE = parse_object("cube")


def cube_world(seeds, landmarks=3):
    return reference_world(CUBE, "articulated", [draw_landmarks(24, landmarks, streams(s).landmarks) for s in seeds])


def save(state, world, directory) -> None:
    """A checkpoint as the pipeline writes one: the learner's arrays and facts, the world's snapshot."""
    arrays, facts = ckpt.reach_arrays(state)
    Checkpoint(directory).write(arrays, facts, world)


def resume(directory, seeds, config=None):
    """A fresh state and world filled from ``directory`` (the configuration the checkpoint names)."""
    arrays, snapshot, facts = Checkpoint(directory).read()
    world = cube_world(seeds)
    state = new_state(world, seeds, config or ckpt.reach_config(facts))
    ckpt.restore_reach(state, arrays, facts)
    world.restore(snapshot)
    return state, world


def test_one_td_step_worked_by_hand():
    """A critic with one hidden unit: v(s) = w2 tanh(w1 . s + b1) + b2, one step of lr delta grad v."""
    net = BatchedMLP((2, 1, 1), [0], dtype=torch.float64)
    w1, b1, w2, b2 = np.array([0.5, -0.25]), 0.1, 0.8, -0.2
    net.w1[0, :, 0] = torch.tensor(w1)
    net.b1[0, 0], net.w2[0, 0, 0], net.b2[0, 0] = b1, w2, b2
    s, s_next = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    v = lambda x: w2 * math.tanh(w1 @ x + b1) + b2  # noqa: E731
    r, gamma, lr = -1.0, 0.95, 0.1
    delta = r + gamma * v(s_next) - v(s)
    got = td_error(torch.tensor([r]), torch.tensor([v(s)]), torch.tensor([v(s_next)]), torch.tensor([False]), gamma)
    assert float(got[0]) == pytest.approx(delta)
    assert float(
        td_error(torch.tensor([1.0]), torch.tensor([v(s)]), torch.tensor([9.0]), torch.tensor([True]), gamma)[0]
    ) == pytest.approx(1 - v(s))
    h = math.tanh(w1 @ s + b1)
    hidden, out = net.forward(torch.tensor(s)[None])
    assert float(out[0, 0]) == pytest.approx(v(s))
    net.ascend(torch.tensor(s)[None], hidden, torch.tensor([[delta]], dtype=torch.float64), lr)
    assert float(net.w2[0, 0, 0]) == pytest.approx(w2 + lr * delta * h)
    assert float(net.b2[0, 0]) == pytest.approx(b2 + lr * delta)
    np.testing.assert_allclose(net.w1[0, :, 0].numpy(), w1 + lr * delta * w2 * (1 - h * h) * s)
    assert float(net.b1[0, 0]) == pytest.approx(b1 + lr * delta * w2 * (1 - h * h))


def test_batched_ascent_matches_autograd():
    net = BatchedMLP((5, 4, 3), [1, 2], dtype=torch.float64)
    x = torch.rand(2, 5, dtype=torch.float64)
    d_out = torch.rand(2, 3, dtype=torch.float64)
    expected = []
    for b in range(2):
        params = [t[b].clone().requires_grad_(True) for t in (net.w1, net.b1, net.w2, net.b2)]
        out = torch.tanh(x[b] @ params[0] + params[1]) @ params[2] + params[3]
        (out * d_out[b]).sum().backward()
        expected.append([(p + 0.1 * p.grad).detach() for p in params])
    h, _ = net.forward(x)
    net.ascend(x, h, d_out, 0.1)
    for b in range(2):
        for got, want in zip((net.w1[b], net.b1[b], net.w2[b], net.b2[b]), expected[b], strict=True):
            torch.testing.assert_close(got, want)


class ScriptedWorld:
    """Hand h reaches the goal on its ``script[h]``-th attempt (0: never); every action allowed."""

    action_names = tuple(f"a{i}" for i in range(10))
    input_size = 13

    def __init__(self, script):
        self.script = np.asarray(script)
        self.batch_size = len(script)
        self.t = np.zeros(self.batch_size, dtype=np.int64)

    def reset(self, start, rngs=None, rows=None):
        self.t[:] = 0

    def step(self, actions, active=None):
        active = np.ones(self.batch_size, bool) if active is None else active
        self.t[active] += 1
        return Percept(allowed=active.copy(), x=np.zeros((self.batch_size, 13)))

    def locations(self):
        return np.where((self.script > 0) & (self.t >= self.script), 1, 0)

    def goal(self):
        return 1


def test_the_baseline_remembers_its_shortest_walk():
    walks = [[30, 50, 0, 20, 25, 0], [0, 0, 80, 0, 90, 60]]  # attempts to the goal per epoch; 0: never
    made = []

    def make(n):
        made.append(n)
        return ScriptedWorld(np.array(walks).ravel())

    attempts, reward = random_walk_with_memory(make, [0, 1], epochs=6, max_attempts=100, chunk=6)
    assert made == [12]
    assert attempts.tolist() == [[30, 30, 30, 20, 20, 20], [100, 100, 80, 80, 80, 60]]
    assert reward.tolist() == [[-28, -28, -28, -18, -18, -18], [-100, -100, -78, -78, -78, -58]]


def test_the_baseline_is_the_same_alone_or_in_a_batch_and_never_grows():
    make = lambda n: reference_world(CUBE, "articulated", [np.array([], dtype=int)] * n)  # noqa: E731
    alone, _ = random_walk_with_memory(make, [4], 300, 100, chunk=70)
    batch, _ = random_walk_with_memory(make, [3, 4], 300, 100, chunk=70)
    np.testing.assert_array_equal(alone[0], batch[1])
    assert (np.diff(batch, axis=1) <= 0).all()


def test_an_epoch_stops_at_the_attempt_cap():
    world = ScriptedWorld([0, 0])  # the goal is never reached
    state = new_state(world, [0, 1], ReachConfig(epochs=4, representation_epochs=2, max_attempts=7))
    world.reset("rl")
    result = run(state, world)
    assert (result.attempts == 7).all() and (result.reward == -7).all()


def stage1(seeds, config, k=3):
    world = cube_world(seeds, k)
    world.reset("rl")
    state = new_state(world, seeds, config)
    while (state.epoch < config.representation_epochs).any():
        stage1_step(state, world, world.goal())
    freeze(state)
    return state, world


def test_frozen_weights_stay_frozen():
    state, world = stage1([0, 1], ReachConfig(epochs=15, representation_epochs=5, max_attempts=40))
    before = [state.learner.w.copy(), state.learner.c.copy()] + [
        t.clone() for t in state.generator.net.tensors().values()
    ]
    actor0 = state.actor.w1.clone()
    run(state, world)
    after = [state.learner.w, state.learner.c, *state.generator.net.tensors().values()]
    for a, b in zip(before, after, strict=True):
        assert (a == b).all()
    assert not torch.equal(actor0, state.actor.w1)  # while the actor did learn


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "torch"])
@pytest.mark.parametrize("mode", ["paper", "paper-literal", "improved"])
def test_fast_paths_equal_the_plain_autograd_loop(mode, compiled):
    seeds = [0, 1]
    state, world = stage1(seeds, ReachConfig(epochs=16, representation_epochs=6, mode=mode, max_attempts=40))
    twin = copy.deepcopy(state)
    fast = run(state, world, compiled=compiled)
    naive = run_naive(twin, [cube_world([s]) for s in seeds])
    np.testing.assert_array_equal(fast.attempts, naive.attempts)
    np.testing.assert_array_equal(fast.reward, naive.reward)


def test_the_compiled_loop_equals_the_torch_step_weight_for_weight(monkeypatch):
    """Many seeds, a run long enough to learn, and a cache too small for it (so that the
    kernel's forgetful branch runs too): same epochs, same weights up to float rounding."""
    monkeypatch.setattr(fused, "CACHE_ENTRIES", 16)
    seeds = list(range(6))
    state, world = stage1(seeds, ReachConfig(epochs=60, representation_epochs=5, mode="improved", max_attempts=60))
    twin, twin_world = copy.deepcopy(state), copy.deepcopy(world)
    compiled = run(state, world, compiled=True)
    plain = run(twin, twin_world, compiled=False)
    np.testing.assert_array_equal(compiled.attempts, plain.attempts)
    np.testing.assert_array_equal(world.state, twin_world.state)
    for net, other in ((state.actor, twin.actor), (state.critic, twin.critic)):
        for name, t in net.tensors().items():
            torch.testing.assert_close(t, other.tensors()[name], rtol=0, atol=1e-5, msg=name)
    assert (compiled.attempts[:, 5:] < 60).any()  # the goal was reached: the run was not all caps


def test_without_a_compiler_the_torch_step_runs_with_one_warning(tmp_path, monkeypatch):
    monkeypatch.setenv(fused.CACHE_ENV, str(tmp_path))  # nothing built yet
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setattr(fused, "_library", None)
    monkeypatch.setattr(fused, "_failure", None)
    with pytest.warns(UserWarning, match="compiled stage-2 loop is unavailable"):
        assert fused.library() is None
    state, world = stage1([0], ReachConfig(epochs=4, representation_epochs=2, max_attempts=10))
    assert not fused.usable(world)
    result = run(state, world)  # the torch step, no second warning
    assert (result.attempts[0] > 0).all()


def test_the_compiled_loop_can_be_switched_off(monkeypatch):
    state, world = stage1([0], ReachConfig(epochs=4, representation_epochs=2, max_attempts=10))
    monkeypatch.setenv(fused.ENGINE_ENV, "torch")
    assert not fused.usable(world)
    with pytest.raises(RuntimeError, match="compiled stage-2 loop cannot run"):
        run(state, world, compiled=True)


def test_same_seed_same_run_alone_or_in_a_batch():
    cfg = ReachConfig(epochs=12, representation_epochs=4, max_attempts=40)
    alone = reach(lambda rngs: cube_world([7]), [7], cfg)
    batch = reach(lambda rngs: cube_world([6, 7]), [6, 7], cfg)
    again = reach(lambda rngs: cube_world([6, 7]), [6, 7], cfg)
    np.testing.assert_array_equal(alone.attempts[0], batch.attempts[1])
    np.testing.assert_array_equal(batch.attempts, again.attempts)


@pytest.mark.parametrize(
    ("stage", "compiled"), [(1, True), (2, False), (2, True)], ids=["stage1", "stage2-torch", "stage2-compiled"]
)
def test_resume_equals_uninterrupted(tmp_path, monkeypatch, stage, compiled):
    monkeypatch.setattr(fused, "CHUNK_EPOCHS", 1)  # the compiled loop offers to stop after each epoch
    seeds, cfg = [0, 1], ReachConfig(epochs=12, representation_epochs=4, max_attempts=40)
    world = cube_world(seeds)
    world.reset("rl")
    whole = run(new_state(world, seeds, cfg), world, compiled=compiled)

    world = cube_world(seeds)
    world.reset("rl")
    state = new_state(world, seeds, cfg)
    steps = [0]

    def stop():  # mid stage 1 after 40 attempts, or mid stage 2 once every hand is past epoch 7
        steps[0] += 1
        return steps[0] >= 40 if stage == 1 else state.frozen and state.epoch.min() >= 7

    run(state, world, stop=stop, compiled=compiled)
    assert state.frozen == (stage == 2) and state.epoch.max() < cfg.epochs  # stopped part-way
    save(state, world, tmp_path)
    resumed_state, world2 = resume(tmp_path, seeds)
    resumed = run(resumed_state, world2)  # the default engine: a torch-path checkpoint resumes compiled too
    np.testing.assert_array_equal(whole.attempts, resumed.attempts)
    np.testing.assert_array_equal(whole.reward, resumed.reward)


@pytest.mark.parametrize(
    "bad", [{"mode": "magic"}, {"epochs": 0}, {"representation_epochs": 60, "epochs": 50}, {"gamma": 1.5}]
)
def test_bad_configs(bad):
    with pytest.raises(BadReachConfig):
        ReachConfig(**bad)


def test_the_literal_reading_caps_every_action_below_a_quarter():
    """softmax(softmax(z) * g) with g in [0, 1]: no action above e / (e + 9), whatever z and g."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from learning.reach import policy

    @settings(max_examples=200, deadline=None)
    @given(
        st.lists(st.floats(-50, 50), min_size=10, max_size=10),
        st.lists(st.floats(0, 1), min_size=10, max_size=10),
    )
    def check(z, g):
        p = policy(torch.tensor([z], dtype=torch.float64), torch.tensor([g], dtype=torch.float64), "paper-literal")
        assert float(p.max()) <= math.e / (math.e + 9) + 1e-9
        logit = policy(torch.tensor([z], dtype=torch.float64), torch.tensor([g], dtype=torch.float64), "paper")
        assert abs(float(logit.sum()) - 1.0) < 1e-9

    check()


@pytest.mark.parametrize(("learner", "mode"), [("hopfield", "improved"), ("clone", "improved"), ("fold", "plan")])
@pytest.mark.parametrize("stage", [1, 2])
def test_another_learners_run_resumes_to_the_same_result(tmp_path, stage, learner, mode):
    """The learner interface carries through goal-oriented learning and its checkpoints (the
    clone HMM and the folding learner fit at 16 and 32 steps, on both sides of the stage-1
    checkpoint; the planner's tables are saved after it)."""
    seeds = [0, 1]
    model = {
        "clone": CloneConfig(units=100, first_fit=16, iterations=3),
        "fold": FoldConfig(units=100, first_fit=16, one_start=True),
    }.get(learner) or reach_learner(learner)
    cfg = ReachConfig(epochs=10, representation_epochs=4, max_attempts=30, learner=model, mode=mode)
    world = cube_world(seeds)
    world.reset("rl")
    whole = run(new_state(world, seeds, cfg), world)  # stage 2 on the torch path: no compiled MSOM loop

    world = cube_world(seeds)
    world.reset("rl")
    state = new_state(world, seeds, cfg)
    steps = [0]

    def stop():
        steps[0] += 1
        return steps[0] >= 40 if stage == 1 else state.frozen and state.epoch.min() >= 6

    run(state, world, stop=stop)
    assert state.frozen == (stage == 2)
    save(state, world, tmp_path)
    resumed_state, world2 = resume(tmp_path, seeds)
    assert isinstance(resumed_state.learner, HopfieldSequence if learner == "hopfield" else CloneHMM)
    if mode == "plan":
        assert resumed_state.frozen == (resumed_state.plan is not None)
    resumed = run(resumed_state, world2)
    np.testing.assert_array_equal(whole.attempts, resumed.attempts)
    # A checkpoint of one learner does not load into the other.
    with pytest.raises(ckpt.BadCheckpoint, match="no msom learner"):
        resume(tmp_path, seeds, dataclasses.replace(cfg, learner=reach_learner("msom"), mode="improved"))
