"""A run's learner-side state as plain arrays and JSON-ready facts, and back: what a checkpoint
holds of a goal-oriented run (``ReachState``) or an exploration run (``ExploreState``).

Every number a run needs to go on exactly as if it had never stopped is here: the learners'
weights, each hand's counters and pattern, the results so far and the random generators'
states. Nothing is pickled, and nothing here touches a file: the studies write the arrays
(``.npz``) and the facts (JSON) beside the world's own snapshot.
"""

from __future__ import annotations

import numpy as np

from learning.explore import DONE, HELD_OUT, ONLINE, ExploreState, PhaseTrace
from learning.reach import ReachConfig, ReachState, build_frozen

REACH_FORMAT = "haptics-reach-checkpoint/1"
EXPLORE_FORMAT = "haptics-explore-checkpoint/1"
TRACES = ("hit", "hit_top", "d_geodesic", "location", "winner", "tries")
"""The per-step series of a ``PhaseTrace``."""


class BadCheckpoint(ValueError):
    """A checkpoint that cannot be resumed (missing, corrupt, from another run)."""


def _check_shape(name: str, value: np.ndarray, current: np.ndarray) -> None:
    if value.shape != current.shape:
        raise BadCheckpoint(f"'{name}' has shape {value.shape}, expected {current.shape}")


def _load_learner(learner, arrays: dict[str, np.ndarray], name: str) -> None:
    mine = {k.removeprefix(f"{name}_"): v for k, v in arrays.items() if k.startswith(f"{name}_")}
    if set(mine) != set(learner.arrays()):
        raise BadCheckpoint(f"no {name} learner in this checkpoint")
    learner.load(mine)


def _load_net(net, arrays: dict[str, np.ndarray], prefix: str) -> None:
    net.load({k: arrays[f"{prefix}_{k}"] for k in ("w1", "b1", "w2", "b2")})


def _rng_states(rngs) -> list[dict]:
    return [r.bit_generator.state for r in rngs]


def _set_rng_states(rngs, states: list[dict]) -> None:
    for rng, st in zip(rngs, states, strict=True):
        rng.bit_generator.state = st


# -- goal-oriented runs ------------------------------------------------------------------------


def reach_arrays(state: ReachState) -> tuple[dict[str, np.ndarray], dict]:
    """``(arrays, facts)`` of a goal-oriented run, between two of its steps."""
    name = state.config.learner.name
    arrays = {
        **{f"{name}_{k}": v for k, v in state.learner.arrays().items()},
        "pattern": state.pattern,
        "epoch": state.epoch,
        "attempts": state.attempts,
        "reward": state.reward,
        "tried": state.tried,
        "history_attempts": state.history_attempts,
        "history_reward": state.history_reward,
        "uniform_buffer": state.uniforms.buffer,
        "uniform_position": state.uniforms.position,
        "felt_steps": state.felt_steps,
        "goal_step": state.goal_step,
        "first_step": state.first_step,
    }
    for prefix, net in (("gen", state.generator.net), ("actor", state.actor), ("critic", state.critic)):
        arrays.update({f"{prefix}_{k}": v.numpy() for k, v in net.tensors().items()})
    if state.frozen:
        arrays.update({"previous": state.cache.previous, "g": state.g, "start_g": state.start_g})
        if state.plan is not None:
            arrays.update({"plan": state.plan, "plan_start": state.plan_start})
    facts = {
        "format": REACH_FORMAT,
        "config": state.config.as_dict(),
        "seeds": state.seeds,
        "frozen": state.frozen,
        "rng_explore": _rng_states(state.rngs_explore),
        "rng_rl": _rng_states(state.rngs_rl),
    }
    return arrays, facts


def _check_format(facts: dict, expected: str) -> None:
    if facts.get("format") != expected:
        raise BadCheckpoint(f"not a {expected} checkpoint (it is {facts.get('format')!r})")


def reach_config(facts: dict) -> ReachConfig:
    """The configuration of the run a checkpoint holds."""
    _check_format(facts, REACH_FORMAT)
    try:
        return ReachConfig.from_dict(facts["config"])
    except (KeyError, TypeError, ValueError) as e:
        raise BadCheckpoint(f"the checkpoint's configuration cannot be read ({type(e).__name__}: {e})") from e


def restore_reach(state: ReachState, arrays: dict[str, np.ndarray], facts: dict) -> None:
    """Fill a fresh ``state`` (built for the same world, seeds and configuration)."""
    _check_format(facts, REACH_FORMAT)
    if facts["seeds"] != state.seeds:
        raise BadCheckpoint(f"a checkpoint of seeds {facts['seeds']}, not {state.seeds}")
    try:
        _load_learner(state.learner, arrays, state.config.learner.name)
        for name in ("pattern", "epoch", "attempts", "reward", "tried", "history_attempts", "history_reward"):
            current = getattr(state, name)
            _check_shape(name, arrays[name], current)
            current[...] = arrays[name]
        for name in ("felt_steps", "goal_step", "first_step"):  # absent from checkpoints before the planner
            if name in arrays:
                _check_shape(name, arrays[name], getattr(state, name))
                getattr(state, name)[...] = arrays[name]
        for prefix, net in (("gen", state.generator.net), ("actor", state.actor), ("critic", state.critic)):
            _load_net(net, arrays, prefix)
    except (KeyError, ValueError) as e:
        if isinstance(e, BadCheckpoint):
            raise
        raise BadCheckpoint(f"malformed checkpoint ({type(e).__name__}: {e})") from e
    _set_rng_states(state.rngs_explore, facts["rng_explore"])
    _set_rng_states(state.rngs_rl, facts["rng_rl"])
    if "uniform_buffer" in arrays:  # draws already taken from rngs_rl but not yet used
        state.uniforms.buffer[...] = arrays["uniform_buffer"]
        state.uniforms.position[...] = arrays["uniform_position"]
    if facts["frozen"]:
        state.learner.learning = state.generator.learning = False
        if state.config.mode == "plan":
            if "plan" not in arrays:
                raise BadCheckpoint("a checkpoint of the plan mode after stage 1 without its plan")
            state.plan, state.plan_start = arrays["plan"].copy(), arrays["plan_start"].copy()
        build_frozen(state)
        state.cache.previous[...] = arrays["previous"]
        state.g[...] = arrays["g"]
        state.start_g[...] = arrays["start_g"]


# -- exploration runs --------------------------------------------------------------------------


def explore_arrays(state: ExploreState) -> tuple[dict[str, np.ndarray], dict]:
    """``(arrays, facts)`` of an exploration run, between two of its steps."""
    name = state.config.learner.name
    arrays = {
        **{f"{name}_{k}": v for k, v in state.learner.arrays().items()},
        **{f"gen_{k}": v.numpy() for k, v in state.generator.net.tensors().items()},
        "hits": state.hits.counts,
        "pattern": state.pattern,
        **{f"online_{k}": getattr(state.online, k) for k in TRACES},
        **{f"dead_{k}": v for k, v in state.dead_ends.arrays().items()},
    }
    if state.held_out is not None:
        arrays.update({f"held_out_{k}": getattr(state.held_out, k) for k in TRACES})
    facts = {
        "format": EXPLORE_FORMAT,
        "config": state.config.as_dict(),
        "seeds": state.seeds,
        "phase": state.phase,
        "t": state.t,
        "rng_actions": _rng_states(r.actions for r in state.streams),
        "rng_heldout": _rng_states(r.heldout for r in state.streams),
    }
    return arrays, facts


def restore_explore(state: ExploreState, arrays: dict[str, np.ndarray], facts: dict) -> None:
    """Fill a fresh ``state`` (``learning.explore.new_state`` for the same world, seeds and
    configuration) with a checkpoint's."""
    _check_format(facts, EXPLORE_FORMAT)
    if facts["seeds"] != state.seeds:
        raise BadCheckpoint(f"a checkpoint of seeds {facts['seeds']}, not {state.seeds}")
    if facts["phase"] not in (ONLINE, HELD_OUT, DONE):
        raise BadCheckpoint(f"unknown phase {facts['phase']!r}")
    try:
        _load_learner(state.learner, arrays, state.config.learner.name)
        _load_net(state.generator.net, arrays, "gen")
        _check_shape("hits", arrays["hits"], state.hits.counts)
        state.hits.load(arrays["hits"])
        for k in TRACES:
            _check_shape(f"online_{k}", arrays[f"online_{k}"], getattr(state.online, k))
            getattr(state.online, k)[...] = arrays[f"online_{k}"]
        if facts["phase"] != ONLINE and state.config.heldout_steps:
            state.held_out = PhaseTrace.empty(len(state.seeds), state.config.heldout_steps)
            for k in TRACES:
                _check_shape(f"held_out_{k}", arrays[f"held_out_{k}"], getattr(state.held_out, k))
                getattr(state.held_out, k)[...] = arrays[f"held_out_{k}"]
        state.pattern = np.array(arrays["pattern"], dtype=np.float64)
        dead = {k.removeprefix("dead_"): v for k, v in arrays.items() if k.startswith("dead_")}
        if dead:  # a checkpoint older than the trap rule has none: nothing remembered
            state.dead_ends.load(dead)
    except (KeyError, ValueError) as e:
        if isinstance(e, BadCheckpoint):
            raise
        raise BadCheckpoint(f"malformed checkpoint ({type(e).__name__}: {e})") from e
    state.phase, state.t = facts["phase"], int(facts["t"])
    if state.phase != ONLINE:
        state.learner.learning = state.generator.learning = False
        state.hits.frozen = True
    _set_rng_states([r.actions for r in state.streams], facts["rng_actions"])
    _set_rng_states([r.heldout for r in state.streams], facts["rng_heldout"])
