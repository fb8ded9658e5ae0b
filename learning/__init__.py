"""The learner: Merge SOM, next-action generator, exploration loop and metrics.

It reaches a world only through ``haptics.world.World``.
"""

from learning.explore import BadConfig, ExploreConfig, ExploreResult, explore
from learning.generator import ActionGenerator, GeneratorConfig
from learning.metrics import HitMap, chance, symmetry_ceiling
from learning.msom import MergeSOM, MSOMConfig

__all__ = [
    "ActionGenerator",
    "BadConfig",
    "ExploreConfig",
    "ExploreResult",
    "GeneratorConfig",
    "HitMap",
    "MSOMConfig",
    "MergeSOM",
    "chance",
    "explore",
    "symmetry_ceiling",
]
