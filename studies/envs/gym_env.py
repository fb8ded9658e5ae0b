"""The haptic tasks as Gymnasium environments: ``haptics/Reach-v0``, ``haptics/Explore-v0``
and ``haptics/Identify-v0`` (``studies.envs.identify``).

``import studies.envs`` registers them; ``gym.make("studies.envs:haptics/Reach-v0")`` imports the
module first (what a vector environment's spawned workers need). Keyword arguments are those of
``studies.envs.task.HapticTask``; ``render_mode="rgb_array"`` draws the hand on the object with
MuJoCo's renderer, which needs an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa`` headless).
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np

from studies.envs.task import TASKS, BadEnvConfig, HapticTask

IDS = {task: f"haptics/{task.capitalize()}-v0" for task in TASKS}
"""Each task's Gymnasium id."""
IDENTIFY_ID = "haptics/Identify-v0"
"""The identification task's id (``studies.envs.identify``: a set of objects, not one world)."""


class HapticEnv(gym.Env):
    """A haptic task as a Gymnasium environment (see ``studies.envs.task``)."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, render_mode: str | None = None, **kwargs):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise BadEnvConfig(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.task = HapticTask(**kwargs)
        self.action_space = gym.spaces.Discrete(self.task.n_actions)
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(self.task.obs_size,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs = self.task.reset(self.np_random)
        return obs, {"location": self.task.location}

    def step(self, action):
        return self.task.step(action)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.task.render()

    def close(self) -> None:
        self.task.close()


def register() -> None:
    """Register the tasks with Gymnasium (once)."""
    for task, env_id in IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="studies.envs.gym_env:HapticEnv", kwargs={"task": task})
    if IDENTIFY_ID not in gym.registry:
        gym.register(id=IDENTIFY_ID, entry_point="studies.envs.identify:IdentifyEnv")
