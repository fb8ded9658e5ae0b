"""The configuration of goal-oriented learning (docs/model.md section 7): modes, learning rates."""

from __future__ import annotations

import dataclasses

import torch

from learning import learners
from learning.generator import GeneratorConfig
from learning.learners import LearnerConfig

MODES = ("paper", "paper-literal", "improved", "plan")
"""Behaviour policies: ``paper`` softmax(z * g) with z the actor's logits and g the generator's
probabilities (docs/model.md section 7); ``paper-literal`` softmax(softmax(z) * g), the printed
formula read as two probability vectors; ``improved`` softmax(z + log g), the generator as a
log-prior, with an on-policy gradient and larger learning rates; ``plan`` no actor-critic: the
fewest expected attempts on the automaton the learner learned (``learning.reach.planner``)."""

PLANNING_LEARNERS = ("clone", "fold")
"""The learners that learn an automaton the ``plan`` mode can plan on."""

LEARNING_RATES = {"paper": (1e-5, 1e-4), "paper-literal": (1e-5, 1e-4), "improved": (1e-3, 1e-3), "plan": (0.0, 0.0)}
"""(actor, critic) learning rates of each mode: the paper's, those of the improved mode, and none
for the planner (its actor and critic are never used)."""


NET_DTYPE = torch.float32
"""Precision of actor and critic: float32 runs the batched products about 4 times faster than
float64 here, and a step of 1e-5 on weights of order 0.1 is still resolved (eps 1.2e-7)."""


class BadReachConfig(ValueError):
    """A goal-oriented run that cannot be run (unknown mode, no epochs...)."""


@dataclasses.dataclass(frozen=True)
class ReachConfig:
    """A goal-oriented run; defaults are recorded in docs/decisions.md."""

    epochs: int = 50_000
    """Epochs in all, the representation epochs included (the paper: 5 x 10^4)."""
    representation_epochs: int = 50
    """Stage 1: epochs of exploration that train MSOM and generator (the paper: 50)."""
    max_attempts: int = 100
    """Attempts, allowed or not, after which an epoch ends without the goal (the paper: 100)."""
    mode: str = "paper"
    """One of ``MODES``."""
    gamma: float = 0.95
    """TD discount factor."""
    actor_lr: float | None = None
    """Actor step size; None: the mode's (``LEARNING_RATES``)."""
    critic_lr: float | None = None
    """Critic step size; None: the mode's."""
    hidden: int = 100
    """Hidden units of actor and critic (the paper: 100-100-A and 100-100-1)."""
    learner: LearnerConfig = dataclasses.field(default_factory=lambda: reach_learner("msom"))
    """The sequence learner and its configuration (``learning.learners``); the MSOM's schedule
    decays over about the executed steps of stage 1 (``reach_learner``). Stage 2 runs compiled
    for the MSOM only."""
    generator: GeneratorConfig = dataclasses.field(default_factory=GeneratorConfig)

    def __post_init__(self) -> None:
        if not callable(getattr(self.learner, "build", None)):
            raise BadReachConfig(f"learner must be a learner configuration (learning.learners), got {self.learner!r}")
        if self.mode not in MODES:
            raise BadReachConfig(f"unknown mode {self.mode!r}; modes are {', '.join(MODES)}")
        if self.mode == "plan" and self.learner.name not in PLANNING_LEARNERS:
            raise BadReachConfig(
                f"mode 'plan' plans on a learned automaton; the {self.learner.name} learner has none "
                f"(use one of: {', '.join(PLANNING_LEARNERS)})"
            )
        if self.epochs < 1:
            raise BadReachConfig(f"epochs must be at least 1, got {self.epochs}")
        if not 0 <= self.representation_epochs <= self.epochs:
            raise BadReachConfig(
                f"representation epochs ({self.representation_epochs}) must lie in 0..epochs ({self.epochs})"
            )
        if self.max_attempts < 1:
            raise BadReachConfig(f"max_attempts must be at least 1, got {self.max_attempts}")
        if not 0.0 <= self.gamma <= 1.0:
            raise BadReachConfig(f"gamma must lie in [0, 1], got {self.gamma}")

    @property
    def learning_rates(self) -> tuple[float, float]:
        actor, critic = LEARNING_RATES[self.mode]
        return (self.actor_lr or actor, self.critic_lr or critic)

    def as_dict(self) -> dict:
        """The configuration as results and checkpoints hold it (the learner with its name)."""
        return {**dataclasses.asdict(self), "learner": learners.as_dict(self.learner)}

    @staticmethod
    def from_dict(data: dict) -> ReachConfig:
        """The configuration ``as_dict`` wrote (or an earlier layout: a learner's name beside one
        sub-configuration per learner)."""
        c = dict(data)
        if isinstance(c.get("learner", "msom"), str):
            name = c.get("learner", "msom")
            c["learner"] = {"name": name, **c.get(name, c["msom"])}
        for old in ("msom", "hopfield", "clone"):
            c.pop(old, None)
        c["learner"] = learners.from_dict(c["learner"])
        c["generator"] = GeneratorConfig(**c["generator"])
        return ReachConfig(**c)


REACH_MSOM_DECAY = 2_500
"""The MSOM's decay steps in goal-oriented learning: about the executed steps of stage 1 (50
epochs of about 50 executed actions), so that the map settles before it freezes."""


def reach_learner(name: str, side: int | None = None) -> LearnerConfig:
    """Learner ``name`` configured for goal-oriented learning (``side`` x ``side`` units): the
    MSOM decays over stage 1, and the folding learner knows that every epoch begins at the RL start."""
    extra = {"msom": {"decay_steps": REACH_MSOM_DECAY}, "fold": {"one_start": True}}.get(name, {})
    return learners.learner_config(name, side, **extra)
