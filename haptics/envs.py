"""Standard RL interfaces: the haptic tasks as Gymnasium and dm_env environments.

Importing this module registers two Gymnasium environments (``gym.make("haptics.envs:haptics/Reach-v0")``
imports it first, which a vector environment's spawned workers need):

- ``haptics/Reach-v0``: the goal task of MODEL.md section 7. Each episode starts at the RL
  start; reward +1 on reaching the goal (``terminated``), -1 for every other attempt, refused
  ones included; ``truncated`` after ``max_attempts`` (100, the paper's cap).
- ``haptics/Explore-v0``: exploration from a random start; reward 1 the first time the hand
  is on a location in an episode, else 0 (``reward="none"``: always 0); ``truncated`` after
  ``max_steps``.

Keyword arguments (to ``gymnasium.make`` and to ``DmEnv``): ``object`` (``cube``, ``cuboid``,
``XxYxZ`` or a mesh file; ``scale``/``units`` for meshes), ``hand`` (``articulated`` or
``unarticulated``), ``world`` (``reference``, ``table``, ``mujoco``), ``landmarks`` (a
count), ``seed`` (draws the landmarks; ``reset(seed=...)`` seeds the starts), ``observation``:
``"x"`` (the input vector x(t), MODEL.md section 4) or ``"msom"`` (the activity pattern of an
MSOM trained by stage 1 of Algorithm 1 on this world and frozen: the s_r our actor-critic
sees; ``learner="hopfield"`` or ``"clone"`` trains that learner in its place). An action is one of
the hand's actions; a refused one leaves the observation as it was (as s_r in Algorithm 1)
and says so in ``info["allowed"]``. ``info["location"]`` is the
ground truth, for analysis only.

``render_mode="rgb_array"`` draws the hand on the object with MuJoCo's renderer, which needs
an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa`` headless); without one, ``render`` raises
``RenderUnavailable`` saying so.
"""

from __future__ import annotations

from typing import Any, ClassVar

import dm_env
import gymnasium as gym
import numpy as np
from dm_env import specs

from haptics.box import BadObject, parse_object
from haptics.patches import PatchedMesh
from haptics.rules import HANDS
from haptics.worlds import PHYSICAL_HANDS, WORLDS, world_factory
from learning.learner import LEARNERS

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
        from learning.seeding import streams

        for name, value, allowed in (
            ("task", task, TASKS),
            ("observation", observation, OBSERVATIONS),
            ("world", world, WORLDS),
            ("hand", hand, HANDS),
            ("reward", reward, ("novelty", "none")),
            ("learner", learner, LEARNERS),
        ):
            if value not in allowed:
                raise BadEnvConfig(f"unknown {name} {value!r}; choose one of {', '.join(allowed)}")
        if world != "reference" and hand not in PHYSICAL_HANDS:
            raise BadEnvConfig(f"the {world} world has the {' and '.join(PHYSICAL_HANDS)} hand only, not {hand!r}")
        if max_attempts < 1 or max_steps < 1:
            raise BadEnvConfig("max_attempts and max_steps must be at least 1")
        try:
            box = parse_object(object, scale=scale, units=units)
        except BadObject as e:
            raise BadEnvConfig(str(e)) from e
        if isinstance(box, PatchedMesh) and world != "mujoco":
            raise BadEnvConfig(f"the {box.name} object is curved: it has the mujoco world only")
        if not 0 <= landmarks <= box.n_locations:
            raise BadEnvConfig(f"landmarks must lie in 0..{box.n_locations}, got {landmarks}")
        self.task, self.observation, self.reward_kind = task, observation, reward
        self.max_attempts, self.max_steps = max_attempts, max_steps
        self.box = box
        self.world = world_factory(box, hand, world, landmarks)([streams(seed).landmarks])
        self.world_name = world
        self.goal = self.world.goal()
        self.n_actions = len(self.world.action_names)
        self.msom = None
        if observation == "msom":
            self.msom = self._representation(seed, representation_epochs, learner)
        self.obs_size = self.world.input_size if self.msom is None else self.msom.pattern_size
        self._obs = np.zeros(self.obs_size, np.float32)
        self.steps = 0
        self.visited: set[int] = set()

    def _representation(self, seed: int, epochs: int, learner: str):
        """Stage 1 of Algorithm 1 on this world: the learner (and generator) trained, then frozen."""
        from learning.reach import ReachConfig, freeze, new_state, stage1_step

        config = ReachConfig(
            epochs=max(epochs, 1), representation_epochs=epochs, max_attempts=self.max_attempts, learner=learner
        )
        state = new_state(self.world, [seed], config)
        self.world.reset("rl")
        while state.epoch[0] < epochs:
            stage1_step(state, self.world, self.goal)
        freeze(state)
        return state.msom

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        if self.task == "reach":
            self.world.reset("rl")
        else:
            self.world.reset("random", [rng])
        if self.msom is not None:
            self.msom.reset_context()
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
        if allowed:
            x = percept.x[:1]
            if self.msom is None:
                self._obs = x[0].astype(np.float32)
            else:
                pattern, _ = self.msom.step(x)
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
        import mujoco

        if not hasattr(self, "_renderer"):
            self._scene_data()
            self._model.vis.headlight.ambient[:] = 0.45  # the scenes have no lights of their own
            self._model.vis.headlight.diffuse[:] = 0.7
            try:
                self._renderer = mujoco.Renderer(self._model, *RENDER_SIZE)
            except Exception as e:  # MuJoCo raises several kinds when it has no GL context
                raise RenderUnavailable(
                    f"rendering needs an OpenGL backend and MuJoCo could not make one ({type(e).__name__}: {e}); "
                    "set MUJOCO_GL=egl or MUJOCO_GL=osmesa (headless) or glfw (with a display) before starting Python"
                ) from e
            cam = mujoco.MjvCamera()
            cam.lookat[:] = np.array(self.box.size, dtype=np.float64) * self._hands.cell / 2
            cam.distance = 3.0 * float(max(self.box.size)) * self._hands.cell
            cam.azimuth, cam.elevation = 225.0, -35.0  # from the start's corner, above
            self._camera = cam
            self._options = mujoco.MjvOption()
            self._options.geomgroup[3] = 1  # the pads (and a polycube's cells) are in group 3
        data = self._scene_data()
        self._renderer.update_scene(data, camera=self._camera, scene_option=self._options)
        return self._renderer.render()

    def _scene_data(self):
        """The model and data that show the hand where the world has it."""
        import mujoco

        from haptics.physics import STATE, PhysicalHands

        hands = getattr(self.world, "hands", None)
        if not hasattr(self, "_hands"):
            if hands is None:  # a table world: draw its discrete state with a hand that never moves
                lm = self.world.landmarks[0].tolist()
                hands = PhysicalHands(self.box, [lm])
            self._hands = hands
            self._model = hands.models[0]
            self._data = mujoco.MjData(self._model)
        if getattr(self.world, "hands", None) is not None:
            mujoco.mj_setState(self._model, self._data, self._hands.state[0], STATE)
            mujoco.mj_forward(self._model, self._data)
        else:
            state = self.world.table.states[int(self.world.state[0])]
            self._hands.pose_data(self._data, state)
        return self._data

    def close(self) -> None:
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            del self._renderer


class HapticEnv(gym.Env):
    """A haptic task as a Gymnasium environment (see the module's docstring)."""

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


class DmEnv(dm_env.Environment):
    """A haptic task as a ``dm_env.Environment``: termination at the goal ends with discount 0,
    truncation (the attempt or step cap) with discount 1."""

    def __init__(self, start_seed: int = 0, **kwargs):
        self.task = HapticTask(**kwargs)
        self._rng = np.random.default_rng(start_seed)
        self._last = True

    def reset(self) -> dm_env.TimeStep:
        self._last = False
        return dm_env.restart(self.task.reset(self._rng))

    def step(self, action) -> dm_env.TimeStep:
        if self._last:
            return self.reset()
        obs, reward, terminated, truncated, _ = self.task.step(int(action))
        if terminated:
            self._last = True
            return dm_env.termination(reward, obs)
        if truncated:
            self._last = True
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    def observation_spec(self):
        return specs.BoundedArray((self.task.obs_size,), np.float32, 0.0, 1.0, name=self.task.observation)

    def action_spec(self):
        return specs.DiscreteArray(self.task.n_actions, name="action")

    def reward_spec(self):
        return specs.Array((), float, name="reward")

    def close(self) -> None:
        self.task.close()


for _task in TASKS:
    _id = f"haptics/{_task.capitalize()}-v0"
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="haptics.envs:HapticEnv", kwargs={"task": _task})
