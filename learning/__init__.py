"""The learner floor: sequence learners (the paper's Merge SOM and two more), the next-action
generator, exploration and its place metrics, goal-oriented learning (Algorithm 1), and the
learners' state as arrays for checkpoints. The runs themselves are ``learning.explore.explore``
and ``learning.reach.reach``.

It reaches a world only through ``haptics.interface.World``, and imports nothing else of
``haptics``: it cannot tell the reference rules, a physics-checked table and live MuJoCo apart.
"""

from learning.explore import BadConfig, ExploreConfig, ExploreResult, ExploreState
from learning.generator import ActionGenerator, GeneratorConfig
from learning.learners import CloneConfig, HopfieldConfig, LearnerConfig, MSOMConfig, SequenceLearner
from learning.metrics import HitMap, chance, symmetry_ceiling
from learning.reach import ReachConfig, ReachResult, ReachState

__all__ = [
    "ActionGenerator",
    "BadConfig",
    "CloneConfig",
    "ExploreConfig",
    "ExploreResult",
    "ExploreState",
    "GeneratorConfig",
    "HitMap",
    "HopfieldConfig",
    "LearnerConfig",
    "MSOMConfig",
    "ReachConfig",
    "ReachResult",
    "ReachState",
    "SequenceLearner",
    "chance",
    "symmetry_ceiling",
]
