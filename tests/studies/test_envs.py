"""The Gymnasium and dm_control environments: checkers, task semantics against the reference
rules, vectorised use, rendering, and the PPO example."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from absl.testing import absltest
from dm_control.rl import control
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

import studies.envs  # noqa: F401 - registers the environments
from haptics.objects import Box
from haptics.physics.scene import SceneConfig, build_model
from haptics.rules import ArticulatedRules, compile_rules
from studies.envs import BadEnvConfig, HapticEnv, RenderUnavailable, load

pytestmark = pytest.mark.mujoco  # every task here has a MuJoCo scene to show its hand

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = [
    {"world": "reference"},
    {"world": "reference", "hand": "unarticulated"},
    {"world": "table", "landmarks": 4},
    {"world": "mujoco"},
    {"world": "mujoco", "hand": "unarticulated", "landmarks": 4},
    {"world": "reference", "observation": "msom", "landmarks": 4, "representation_epochs": 3},
    {"world": "reference", "observation": "msom", "learner": "hopfield", "representation_epochs": 3},
]


@pytest.mark.parametrize("task", ["Reach", "Explore"])
@pytest.mark.parametrize("kwargs", CONFIGS, ids=lambda k: "-".join(str(v) for v in k.values()))
def test_the_environments_pass_gymnasiums_checker(task, kwargs):
    env = gym.make(f"haptics/{task}-v0", **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    for _ in range(30):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and isinstance(info["allowed"], bool)
        if terminated or truncated:
            env.reset()
    env.close()


def test_the_reach_task_follows_the_reference_rules():
    table = compile_rules(ArticulatedRules(Box((2, 2, 2))))
    env = gym.make("haptics/Reach-v0")
    obs, _ = env.reset(seed=0)
    assert not obs.any()  # nothing felt yet
    refused = int(np.flatnonzero(table.next[table.start] < 0)[0])
    again, reward, terminated, truncated, info = env.step(refused)
    assert not info["allowed"] and reward == -1 and not terminated and not truncated
    assert np.array_equal(again, obs)  # a refused attempt leaves the observation as it was
    env.reset(seed=0)
    path = table.shortest_to_goal()  # the independent answer: BFS on the compiled rules
    rewards = []
    for k, a in enumerate(path):
        obs, reward, terminated, truncated, info = env.step(int(a))
        rewards.append(reward)
        assert info["allowed"] and obs[int(a)] == 1.0  # the felt event is the action
        assert terminated == (k == len(path) - 1) and not truncated
    assert rewards == [-1.0] * (len(path) - 1) + [1.0]
    assert info["location"] == table.goal


def test_the_reach_task_truncates_at_the_attempt_cap():
    env = gym.make("haptics/Reach-v0", max_attempts=5)
    env.reset(seed=0)
    table = compile_rules(ArticulatedRules(Box((2, 2, 2))))
    refused = int(np.flatnonzero(table.next[table.start] < 0)[0])
    ends = [env.step(refused)[3] for _ in range(5)]
    assert ends == [False] * 4 + [True]


def test_the_explore_reward_counts_new_locations():
    env = gym.make("haptics/Explore-v0", max_steps=200)
    _, info = env.reset(seed=5)
    seen, total = {info["location"]}, 0.0
    truncated = False
    while not truncated:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert not terminated
        total += reward
        seen.add(info["location"])
    assert total == len(seen) - 1 > 3


def test_resets_with_the_same_seed_repeat_the_episode():
    def episode(seed):
        env = gym.make("haptics/Explore-v0", world="table", landmarks=3, seed=seed)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(50):
            out.append(env.step(env.action_space.sample())[0])
        return np.array(out)

    assert np.array_equal(episode(1), episode(1)) and not np.array_equal(episode(1), episode(2))


@pytest.mark.parametrize("kind", ["sync", "async"])
def test_vector_environments_step_like_single_ones(kind):
    # "module:id" imports studies.envs (which registers the ids) in a spawned worker too
    make = [lambda i=i: gym.make("studies.envs:haptics/Explore-v0", landmarks=2, seed=i) for i in range(2)]
    vec = gym.vector.SyncVectorEnv(make) if kind == "sync" else gym.vector.AsyncVectorEnv(make, context="spawn")
    obs, _ = vec.reset(seed=[10, 11])
    singles = [f() for f in make]
    single_obs = [env.reset(seed=s)[0] for env, s in zip(singles, (10, 11), strict=True)]
    assert np.array_equal(obs, np.stack(single_obs))
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.integers(10, size=2)
        obs, reward, _, _, _ = vec.step(actions)
        expected = [env.step(int(a)) for env, a in zip(singles, actions, strict=True)]
        assert np.array_equal(obs, np.stack([e[0] for e in expected]))
        assert np.array_equal(reward, [e[1] for e in expected])
    vec.close()


class TestControlReach(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return load("reach", landmarks=2)


class TestControlExplore(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return load("explore", max_steps=50)


@pytest.mark.mujoco
class TestControlPhysics(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return load("reach", world="mujoco")

    def make_action_sequence(self):
        for _ in range(40):  # a physical step is slow: fewer than the mixin's 100
            yield self.make_action()


def test_the_dm_control_environment_ends_episodes_by_termination_and_truncation():
    env = load("reach")
    assert isinstance(env, control.Environment) and env.control_timestep() == pytest.approx(0.2)
    table = compile_rules(ArticulatedRules(Box((2, 2, 2))))
    assert env.reset().first()
    for a in table.shortest_to_goal():
        step = env.step(int(a))
    assert step.last() and step.discount == 0.0 and step.reward == 1.0
    env = load("reach", max_attempts=3)
    env.reset()
    refused = int(np.flatnonzero(table.next[table.start] < 0)[0])
    steps = [env.step(refused) for _ in range(3)]
    assert [s.last() for s in steps] == [False, False, True] and steps[-1].discount == 1.0
    assert env.step(0).first()  # after the last step, step() starts a new episode


@pytest.mark.mujoco
@pytest.mark.parametrize("world", ["reference", "mujoco"])
def test_the_dm_control_physics_shows_the_hand_where_the_world_has_it(world):
    """What dm_control's viewer draws: the physics' palm sits where the world's hand is."""
    env = load("reach", world=world)
    env.reset()
    physics, task = env.physics, env.task.task
    palm = physics.model.name2id("hand/palm", "geom")
    for a in [0, 2, 0, 4, 1, 6]:
        env.step(a)
        expected = mujoco.MjData(task.scene())
        task.show(expected)
        np.testing.assert_allclose(physics.data.geom_xpos[palm], expected.geom_xpos[palm])
    assert np.linalg.norm(physics.data.geom_xpos[palm] - np.array([0.05, 0.05, 0.1])) < 0.2  # on the cube


def test_every_actuator_of_the_hand_is_bounded():
    model = build_model(Box((2, 2, 2)), [], SceneConfig())
    assert model.nu == 7
    assert model.actuator_ctrllimited.all() and np.isfinite(model.actuator_ctrlrange).all()
    assert model.actuator_forcelimited.all() and np.isfinite(model.actuator_forcerange).all()


def test_bad_arguments_name_the_problem():
    for kwargs, needle in (
        ({"world": "moon"}, "unknown world"),
        ({"object": "sphere"}, "unknown object"),
        ({"observation": "pixels"}, "unknown observation"),
        ({"landmarks": 99}, "more than the 24 locations"),
    ):
        with pytest.raises(BadEnvConfig, match=needle):
            gym.make("haptics/Reach-v0", **kwargs)


RENDER = """
import gymnasium as gym, numpy as np, studies.envs
env = gym.make("haptics/Reach-v0", render_mode="rgb_array", world="{world}")
env.reset(seed=0)
frame = env.render()
env.step(0)
moved = env.render()
print(frame.shape, frame.dtype, int(frame.std() > 10), int(np.abs(moved.astype(int) - frame).sum() > 0))
"""


def _render(world: str, gl: str):
    env = {**os.environ, "MUJOCO_GL": gl}
    return subprocess.run(
        [sys.executable, "-c", RENDER.format(world=world)], capture_output=True, text=True, env=env, cwd=ROOT
    )


@pytest.mark.parametrize("world", ["reference", "mujoco"])
def test_rgb_array_rendering_draws_the_hand_moving(world):
    r = _render(world, "egl")
    if r.returncode != 0 and "RenderUnavailable" in r.stderr:
        pytest.skip("no EGL on this machine: rendering is unavailable (the error is tested below)")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["(240,", "320,", "3)", "uint8", "1", "1"]


def test_rendering_without_opengl_says_what_to_set():
    r = _render("reference", "disable")
    assert r.returncode != 0 and "RenderUnavailable" in r.stderr and "MUJOCO_GL=egl" in r.stderr
    with pytest.raises(BadEnvConfig, match="render_mode"):
        HapticEnv(render_mode="human")
    assert RenderUnavailable.__mro__[1] is RuntimeError


@pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None,
    reason="stable-baselines3 is not installed (pip install -e '.[rl]'): the PPO example is not run",
)
def test_the_ppo_example_runs_and_reports_beside_our_actor_critic(tmp_path, script):
    import json

    out = tmp_path / "sb3.json"
    script("sb3_reach.py", "--timesteps", "1100", "--seeds", "1", "--representation-epochs", "5", "--json", out)
    result = json.loads(out.read_text())
    assert result["optimum"] == 8 and result["timesteps"] == 1100 and result["representation_epochs"] == 5
    for name in ("ppo", "actor_critic", "random_walk"):
        assert 8 <= result[name]["median_attempts"] <= 100
