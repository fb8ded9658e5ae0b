"""Goal-oriented learning (section 5 of the paper, Algorithm 1): stage 1 trains the learner and
the generator by exploration from the RL start, stage 2 an actor and a critic by TD on the frozen
pattern; beside it, the random walk with memory it is measured against (docs/model.md section 7)."""

from learning.reach.baseline import random_walk_with_memory
from learning.reach.config import (
    LEARNING_RATES,
    MODES,
    NET_DTYPE,
    REACH_MSOM_DECAY,
    BadReachConfig,
    ReachConfig,
    reach_learner,
)
from learning.reach.loop import reach, run
from learning.reach.naive import run_naive
from learning.reach.stage1 import build_frozen, freeze, stage1_step
from learning.reach.stage2 import policy, stage2_step, td_error
from learning.reach.state import ReachResult, ReachState, Uniforms, new_state

__all__ = [
    "LEARNING_RATES",
    "MODES",
    "NET_DTYPE",
    "REACH_MSOM_DECAY",
    "BadReachConfig",
    "ReachConfig",
    "ReachResult",
    "ReachState",
    "Uniforms",
    "build_frozen",
    "freeze",
    "new_state",
    "policy",
    "random_walk_with_memory",
    "reach",
    "reach_learner",
    "run",
    "run_naive",
    "stage1_step",
    "stage2_step",
    "td_error",
]
