"""``haptics/Identify-v0``: Gymnasium's checker, and the task's rewards against the reference rules."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import studies.envs  # noqa: F401 - registers the environments
from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.seeding import streams
from studies.envs import BadEnvConfig

SMALL = ("1x1x1", "cube", "L")


@pytest.mark.parametrize("world, objects", [("reference", SMALL), ("table", ("1x1x1", "2x1x1"))])
def test_the_identify_task_passes_gymnasiums_checker(world, objects):
    env = gym.make("haptics/Identify-v0", objects=objects, world=world)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.n == 10 + len(objects)
    env.close()


def test_hand_actions_follow_the_rules_and_an_answer_ends_the_episode():
    env = gym.make("haptics/Identify-v0", objects=SMALL, landmarks=2, seed=5, step_cost=0.05)
    obs, info = env.reset(seed=1)
    assert not obs.any()
    k = info["object"]
    # the same object, landmarks and start, stepped by the reference rules beside the task
    box = parse_object(SMALL[k])
    rules = reference_world(box, "articulated", [draw_landmarks(box.n_locations, 2, streams(5 + k).landmarks)])
    rules.state[:] = env.unwrapped.task.world.state
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = int(rng.integers(10))
        obs, reward, terminated, truncated, info = env.step(a)
        percept = rules.step(np.array([a]))
        assert info["allowed"] == bool(percept.allowed[0]) and reward == -0.05
        if percept.allowed[0]:
            np.testing.assert_array_equal(obs, percept.x[0])
        assert not terminated and not truncated
    wrong = (k + 1) % 3
    _, reward, terminated, _, info = env.step(10 + wrong)
    assert (reward, terminated, info["correct"]) == (0.0, True, False)
    env.reset(seed=1)
    _, reward, terminated, _, info = env.step(10 + k)
    assert (reward, terminated, info["correct"]) == (1.0, True, True)


def test_episodes_draw_every_object_and_end_at_the_step_limit():
    env = gym.make("haptics/Identify-v0", objects=SMALL, max_steps=3)
    seen = set()
    for seed in range(30):
        _, info = env.reset(seed=seed)
        seen.add(info["object"])
    assert seen == {0, 1, 2}
    truncated = [env.step(0)[3] for _ in range(3)]
    assert truncated == [False, False, True]


def test_bad_settings_are_named():
    with pytest.raises(BadEnvConfig, match="two objects or more"):
        gym.make("haptics/Identify-v0", objects=("cube",))
    with pytest.raises(BadEnvConfig, match="unknown object"):
        gym.make("haptics/Identify-v0", objects=("cube", "no-such-thing"))
    with pytest.raises(BadEnvConfig, match="max_steps"):
        gym.make("haptics/Identify-v0", objects=SMALL, max_steps=0)


def test_the_lift_action_puts_the_hand_down_elsewhere_and_passes_the_checker():
    env = gym.make("haptics/Identify-v0", objects=SMALL, lift=True, step_cost=0.05)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.n == 10 + 3 + 1
    lift = env.unwrapped.task.lift
    assert lift == 13
    env.reset(seed=4)
    task = env.unwrapped.task
    where, moved = [int(task.world.state[0])], 0
    for _ in range(10):
        obs, reward, terminated, truncated, info = env.step(lift)
        assert info["lifted"] and reward == -0.05 and not obs.any() and not (terminated or truncated)
        moved += int(task.world.state[0]) != where[-1]
        where.append(int(task.world.state[0]))
    assert moved >= 5 and info["steps"] == 10  # a random start each time: it lands elsewhere
    # with the same seed the same starts
    env.reset(seed=4)
    again = [int(task.world.state[0])]
    for _ in range(10):
        env.step(lift)
        again.append(int(task.world.state[0]))
    assert again == where
    # without it, that index is not an action
    plain = gym.make("haptics/Identify-v0", objects=SMALL)
    plain.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be in 0\.\.12"):
        plain.unwrapped.step(13)
