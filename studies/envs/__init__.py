"""Standard RL interfaces to the haptic tasks: Gymnasium environments (registered on import as
``haptics/Reach-v0``, ``haptics/Explore-v0`` and ``haptics/Identify-v0``) and dm_control environments (``load``), both
over ``HapticTask``, which runs the task on any world."""

from studies.envs.control import HapticControlTask, HapticPhysics, load
from studies.envs.gym_env import IDENTIFY_ID, IDS, HapticEnv, register
from studies.envs.identify import IdentifyEnv, IdentifyTask
from studies.envs.task import OBSERVATIONS, TASKS, BadEnvConfig, HapticTask, RenderUnavailable

register()

__all__ = [
    "IDENTIFY_ID",
    "IDS",
    "OBSERVATIONS",
    "TASKS",
    "BadEnvConfig",
    "HapticControlTask",
    "HapticEnv",
    "HapticPhysics",
    "HapticTask",
    "IdentifyEnv",
    "IdentifyTask",
    "RenderUnavailable",
    "load",
    "register",
]
