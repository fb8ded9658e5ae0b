"""The haptic tasks as dm_control environments: a ``dm_control.rl.control.Environment`` over a
``dm_control.mujoco.Physics`` of the hand's scene, loaded suite-style by ``load(task, ...)``.

It is a ``dm_env.Environment`` (reaching the goal ends an episode with discount 0, the attempt
or step cap with discount 1, and ``step()`` after the last step starts a new one), and its
``physics`` shows the world's first hand, so that ``dm_control.viewer`` can drive the hand on a
machine with a display::

    from dm_control import viewer
    from studies.envs import load
    viewer.launch(lambda: load("reach", world="mujoco"))

An action is one of the hand's ten motions, which the world runs whole (sensed, and undone when
refused): one control step of the environment is one attempt, ``MOTION_SECONDS`` of simulated
time. The physics mirrors the world's hand; stepping it leaves the simulation to the world.
"""

from __future__ import annotations

import collections

import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from studies.envs.task import HapticTask

MOTION_SECONDS = 0.2
"""Simulated time of one motion (``haptics.physics.motion.MotionConfig``: 0.15 s move, 0.05 s hold)."""


class HapticPhysics(dm_mujoco.Physics):
    """The scene of a haptic task, showing its hand where the world has it."""

    task: HapticTask | None = None

    def step(self, nstep: int = 1) -> None:
        """The world has already run the motion; the physics shows its end."""
        self.after_reset()

    def after_reset(self) -> None:
        if self.task is not None:
            self.task.show(self.data.ptr)


class HapticControlTask(control.Task):
    """A ``HapticTask`` as a dm_control task: the observation named after the task's kind of
    observation (``x`` or ``msom``), the reward and ends the task computes."""

    def __init__(self, task: HapticTask, start_seed: int = 0):
        self.task = task
        self._rng = np.random.default_rng(start_seed)
        self._obs = np.zeros(task.obs_size, np.float32)
        self._reward, self._end = 0.0, None

    def initialize_episode(self, physics: HapticPhysics) -> None:
        self._obs = self.task.reset(self._rng)
        self._reward, self._end = 0.0, None

    def before_step(self, action, physics: HapticPhysics) -> None:
        obs, reward, terminated, truncated, _ = self.task.step(int(action))
        self._obs, self._reward = obs, reward
        self._end = 0.0 if terminated else 1.0 if truncated else None

    def after_step(self, physics: HapticPhysics) -> None:
        pass

    def action_spec(self, physics: HapticPhysics) -> specs.DiscreteArray:
        return specs.DiscreteArray(self.task.n_actions, name="action")

    def observation_spec(self, physics: HapticPhysics) -> dict:
        name = self.task.observation
        return collections.OrderedDict({name: specs.BoundedArray((self.task.obs_size,), np.float32, 0.0, 1.0, name)})

    def get_observation(self, physics: HapticPhysics) -> dict:
        return collections.OrderedDict({self.task.observation: self._obs.copy()})

    def get_reward(self, physics: HapticPhysics) -> float:
        return float(self._reward)

    def get_termination(self, physics: HapticPhysics) -> float | None:
        return self._end


def load(task: str = "reach", start_seed: int = 0, **kwargs) -> control.Environment:
    """A haptic task (``reach`` or ``explore``) as a dm_control environment; ``start_seed``
    seeds the episodes' starts, ``kwargs`` are those of ``studies.envs.task.HapticTask``."""
    haptic = HapticTask(task=task, **kwargs)
    physics = HapticPhysics.from_model(wrapper.MjModel(haptic.scene()))
    physics.task = haptic
    n_sub_steps = max(1, round(MOTION_SECONDS / physics.timestep()))
    return control.Environment(physics, HapticControlTask(haptic, start_seed), n_sub_steps=n_sub_steps)
