"""Which object is this, as a Gymnasium task: ``haptics/Identify-v0`` (issue 20).

Each episode puts the hand on one object of a set, drawn uniformly by the environment's
generator, at a random start. An action is one of the hand's actions (``0 .. A - 1``) or an
answer, "this is object k" (``A + k``). A hand action costs ``step_cost``; an answer ends the
episode (``terminated``) with reward 1 if right and 0 if wrong; ``truncated`` after
``max_steps`` hand actions without an answer. The observation is x(t), the input vector felt
after the last allowed action (docs/model.md section 4; zeros before the first), as in the other
tasks; a refused action leaves it as it was and says so in ``info["allowed"]``.
``info["object"]`` and ``info["location"]`` are the ground truth, for analysis only.

With ``lift=True`` one more action, the last (``A + n``), lifts the hand and puts it down
elsewhere: a random start, as at an episode's start, with the observation zeros again; it costs
``step_cost`` and counts as a step. ``haptics identify --lift-every`` lifts on a schedule; here
the agent chooses when.

Keyword arguments: ``objects`` (default the distinct set of ``haptics identify``), ``hand``,
``world`` (``reference``, ``table`` or ``mujoco``), ``landmarks`` (per object), ``seed`` (object
``i``'s landmarks are drawn from ``streams(seed + i)``, as ``haptics identify --model-seed``
draws them, so that its saved models fit this task's objects), ``step_cost``, ``max_steps``,
``lift``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from haptics.objects import BadObject
from haptics.worlds import BadWorld
from learning.identify import BadIdentify
from studies.envs.task import BadEnvConfig
from studies.identify import SETS, IdentifySpec, factories, landmarks_of


class IdentifyTask:
    """The hand on one object of a set per episode, and the answer it gives."""

    def __init__(
        self,
        objects: Sequence[str] = SETS["distinct"],
        hand: str = "articulated",
        world: str = "reference",
        landmarks: int = 4,
        seed: int = 0,
        step_cost: float = 0.01,
        max_steps: int = 300,
        lift: bool = False,
    ):
        if max_steps < 1 or step_cost < 0:
            raise BadEnvConfig(f"max_steps must be at least 1 and step_cost 0 or more, got {max_steps}, {step_cost}")
        try:
            spec = IdentifySpec(tuple(objects), hand, world, landmarks, 1, seed)
            made = factories(spec)
        except (BadObject, BadWorld, BadIdentify) as e:
            raise BadEnvConfig(str(e)) from e
        self.names = list(spec.objects)
        self.worlds = [f.build([landmarks_of(spec, f, i)]) for i, f in enumerate(made)]
        sizes = {w.input_size for w in self.worlds}
        if len(sizes) != 1:
            raise BadEnvConfig(f"the objects' inputs differ in size ({sorted(sizes)}): give them as many landmarks")
        self.n_hand_actions = len(self.worlds[0].action_names)
        self.lift = self.n_hand_actions + len(self.names) if lift else None
        """The lift action's index (None without it)."""
        self.n_actions = self.n_hand_actions + len(self.names) + bool(lift)
        self.obs_size = sizes.pop()
        self.step_cost, self.max_steps = step_cost, max_steps
        self.current, self.steps = 0, 0
        self._obs = np.zeros(self.obs_size, np.float32)
        self._rng = np.random.default_rng(0)  # the environment's generator, from each reset

    @property
    def world(self):
        return self.worlds[self.current]

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        self.current = int(rng.integers(len(self.worlds)))
        self._rng = rng
        self.steps = 0
        self._put_down()
        return self._obs.copy()

    def _put_down(self) -> None:
        """The hand at a random start of the current object, nothing felt there yet."""
        self.world.reset("random", [self._rng])
        self._obs = np.zeros(self.obs_size, np.float32)

    def info(self, **more) -> dict[str, Any]:
        return {"object": self.current, "location": int(self.world.locations()[0]), "steps": self.steps, **more}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = int(action)
        if not 0 <= a < self.n_actions:
            raise ValueError(f"action must be in 0..{self.n_actions - 1}, got {action!r}")
        if a == self.lift:
            self._put_down()
            self.steps += 1
            truncated = self.steps >= self.max_steps
            return self._obs.copy(), -self.step_cost, False, truncated, self.info(allowed=True, lifted=True)
        if a >= self.n_hand_actions:
            answer = a - self.n_hand_actions
            right = answer == self.current
            return self._obs.copy(), float(right), True, False, self.info(answer=answer, correct=right)
        percept = self.world.step(np.array([a]))
        allowed = bool(percept.allowed[0])
        if allowed:
            self._obs = percept.x[0].astype(np.float32)
        self.steps += 1
        truncated = self.steps >= self.max_steps
        return self._obs.copy(), -self.step_cost, False, truncated, self.info(allowed=allowed)


class IdentifyEnv(gym.Env):
    """``IdentifyTask`` as a Gymnasium environment."""

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, render_mode: str | None = None, **kwargs):
        if render_mode is not None:
            raise BadEnvConfig(f"haptics/Identify-v0 does not render, got render_mode={render_mode!r}")
        self.task = IdentifyTask(**kwargs)
        self.action_space = gym.spaces.Discrete(self.task.n_actions)
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(self.task.obs_size,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs = self.task.reset(self.np_random)
        return obs, self.task.info()

    def step(self, action):
        return self.task.step(action)
