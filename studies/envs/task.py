"""One hand on one world and a task on it: what the Gymnasium and dm_control environments wrap.

- ``reach``: the goal task of docs/model.md section 7. Each episode starts at the RL start;
  reward +1 on reaching the goal (``terminated``), -1 for every other attempt, refused ones
  included; ``truncated`` after ``max_attempts`` (100, the paper's cap).
- ``explore``: exploration from a random start; reward 1 the first time the hand is on a
  location in an episode, else 0 (``reward="none"``: always 0); ``truncated`` after ``max_steps``.

Keyword arguments: ``object`` (``cube``, ``cuboid``, ``XxYxZ`` or a mesh file; ``scale``/``units``
for meshes), ``hand`` (``articulated`` or ``unarticulated``), ``world`` (``reference``,
``table``, ``mujoco``), ``landmarks`` (a count), ``seed`` (draws the landmarks; the episodes'
starts are seeded by the environment's reset), ``observation``: ``"x"`` (the input vector x(t),
docs/model.md section 4) or ``"msom"`` (the activity pattern of a learner trained by stage 1 of
Algorithm 1 on this world and frozen: the s_r our actor-critic sees; ``learner="hopfield"`` or
``"clone"`` trains that learner in the MSOM's place). An action is one of the hand's actions; a
refused one leaves the observation as it was (as s_r in Algorithm 1) and says so in
``info["allowed"]``. ``info["location"]`` is the ground truth, for analysis only.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from haptics.objects import BadObject
from haptics.physics import PhysicalHands
from haptics.physics.hands import STATE
from haptics.worlds import BadWorld, WorldFactory, WorldSpec
from learning.learners import LEARNERS
from learning.reach import ReachConfig, freeze, new_state, reach_learner, stage1_step
from learning.seeding import streams

TASKS = ("reach", "explore")
OBSERVATIONS = ("x", "msom")
RENDER_SIZE = (240, 320)
"""Height and width of a rendered frame, in pixels."""


class BadEnvConfig(ValueError):
    """An environment that cannot be made (unknown object, world, hand...)."""


class RenderUnavailable(RuntimeError):
    """No OpenGL backend for MuJoCo's renderer."""


class HapticTask:
    """One hand on one world, and a task on it: what both APIs wrap."""

    def __init__(
        self,
        task: str = "reach",
        object: str = "cube",
        hand: str = "articulated",
        world: str = "reference",
        landmarks: int = 0,
        seed: int = 0,
        observation: str = "x",
        max_attempts: int = 100,
        max_steps: int = 1000,
        reward: str = "novelty",
        representation_epochs: int = 50,
        scale: float | None = None,
        units: str | None = None,
        learner: str = "msom",
    ):
        for name, value, allowed in (
            ("task", task, TASKS),
            ("observation", observation, OBSERVATIONS),
            ("reward", reward, ("novelty", "none")),
            ("learner", learner, LEARNERS),
        ):
            if value not in allowed:
                raise BadEnvConfig(f"unknown {name} {value!r}; choose one of {', '.join(allowed)}")
        if max_attempts < 1 or max_steps < 1:
            raise BadEnvConfig("max_attempts and max_steps must be at least 1")
        spec = WorldSpec(object=object, hand=hand, world=world, landmarks=landmarks, scale=scale, units=units)
        try:
            factory = WorldFactory(spec)
        except (BadObject, BadWorld) as e:
            raise BadEnvConfig(str(e)) from e
        self.task, self.observation, self.reward_kind = task, observation, reward
        self.max_attempts, self.max_steps = max_attempts, max_steps
        self.obj = factory.obj
        self.world = factory([streams(seed).landmarks])
        self.goal = self.world.goal()
        self.n_actions = len(self.world.action_names)
        self.learner = None
        if observation == "msom":
            self.learner = self._representation(seed, representation_epochs, learner)
        self.obs_size = self.world.input_size if self.learner is None else self.learner.pattern_size
        self._obs = np.zeros(self.obs_size, np.float32)
        self.steps = 0
        self.visited: set[int] = set()

    def _representation(self, seed: int, epochs: int, learner: str):
        """Stage 1 of Algorithm 1 on this world: the learner (and generator) trained, then frozen."""
        config = ReachConfig(
            epochs=max(epochs, 1),
            representation_epochs=epochs,
            max_attempts=self.max_attempts,
            learner=reach_learner(learner),
        )
        state = new_state(self.world, [seed], config)
        self.world.reset("rl")
        while state.epoch[0] < epochs:
            stage1_step(state, self.world, self.goal)
        freeze(state)
        return state.learner

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        if self.task == "reach":
            self.world.reset("rl")
        else:
            self.world.reset("random", [rng])
        if self.learner is not None:
            self.learner.reset_context()
            self._obs = np.full(self.obs_size, 1.0 / self.obs_size, np.float32)  # nothing known yet
        else:
            self._obs = np.zeros(self.obs_size, np.float32)  # nothing felt yet
        self.steps = 0
        self.visited = {self.location}
        return self._obs.copy()

    @property
    def location(self) -> int:
        return int(self.world.locations()[0])

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = int(action)
        if not 0 <= a < self.n_actions:
            raise ValueError(f"action must be in 0..{self.n_actions - 1}, got {action!r}")
        percept = self.world.step(np.array([a]))
        allowed = bool(percept.allowed[0])
        if not allowed and self.learner is not None:
            self.learner.refused(np.array([a]), np.array([True]))
        if allowed:
            x = percept.x[:1]
            if self.learner is None:
                self._obs = x[0].astype(np.float32)
            else:
                pattern, _ = self.learner.step(x)
                self._obs = pattern[0].astype(np.float32)
        self.steps += 1
        location = self.location
        if self.task == "reach":
            terminated = location == self.goal
            reward = 1.0 if terminated else -1.0
            truncated = not terminated and self.steps >= self.max_attempts
        else:
            terminated = False
            reward = 1.0 if self.reward_kind == "novelty" and location not in self.visited else 0.0
            truncated = self.steps >= self.max_steps
        self.visited.add(location)
        info = {"allowed": allowed, "location": location, "attempts": self.steps}
        return self._obs.copy(), reward, terminated, truncated, info

    # -- drawing -------------------------------------------------------------------------------

    def render(self) -> np.ndarray:
        if not hasattr(self, "_renderer"):
            model = self.scene()
            model.vis.headlight.ambient[:] = 0.45  # the scenes have no lights of their own
            model.vis.headlight.diffuse[:] = 0.7
            try:
                self._renderer = mujoco.Renderer(model, *RENDER_SIZE)
            except Exception as e:  # MuJoCo raises several kinds when it has no GL context
                raise RenderUnavailable(
                    f"rendering needs an OpenGL backend and MuJoCo could not make one ({type(e).__name__}: {e}); "
                    "set MUJOCO_GL=egl or MUJOCO_GL=osmesa (headless) or glfw (with a display) before starting Python"
                ) from e
            cam = mujoco.MjvCamera()
            cam.lookat[:] = np.array(self.obj.size, dtype=np.float64) * self._hands.cell / 2
            cam.distance = 3.0 * float(max(self.obj.size)) * self._hands.cell
            cam.azimuth, cam.elevation = 225.0, -35.0  # from the start's corner, above
            self._camera = cam
            self._options = mujoco.MjvOption()
            self._options.geomgroup[3] = 1  # the pads (and a polycube's cells) are in group 3
        self._renderer.update_scene(self.show(), camera=self._camera, scene_option=self._options)
        return self._renderer.render()

    def scene(self) -> mujoco.MjModel:
        """The MuJoCo model that shows the hand: the world's own (physical worlds), or a scene
        with a hand that never moves, posed at each discrete state (table worlds)."""
        if not hasattr(self, "_hands"):
            hands = getattr(self.world, "hands", None)
            if hands is None:
                hands = PhysicalHands(self.obj, [self.world.landmarks[0].tolist()])
            self._hands = hands
            self._data = mujoco.MjData(hands.models[0])
        return self._hands.models[0]

    def show(self, data: mujoco.MjData | None = None) -> mujoco.MjData:
        """``data`` (of ``scene()``; default the task's own) set to where the world has the hand."""
        model = self.scene()
        data = self._data if data is None else data
        if getattr(self.world, "hands", None) is not None:
            mujoco.mj_setState(model, data, self._hands.state[0], STATE)
            mujoco.mj_forward(model, data)
        else:
            self._hands.pose_data(data, self.world.table.states[int(self.world.state[0])])
        return data

    def close(self) -> None:
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            del self._renderer
