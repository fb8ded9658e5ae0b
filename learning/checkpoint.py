"""Checkpoints of goal-oriented runs: plain arrays (``.npz``, never pickled) and JSON.

A checkpoint holds every number a run needs to go on exactly as if it had never stopped:
the learners' weights, each hand's counters and pattern, the results so far, the world's own
state and the random generators' states. Both files are written atomically; the JSON names
the SHA-256 of the arrays, so a half-written or mismatched pair is refused by name.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
from pathlib import Path

import numpy as np

from learning.clone import CloneConfig
from learning.generator import GeneratorConfig
from learning.hopfield import HopfieldConfig
from learning.msom import MSOMConfig
from learning.reach import ReachConfig, ReachState, build_frozen

FORMAT = "haptics-reach-checkpoint/1"
ARRAYS = "checkpoint.npz"
META = "checkpoint.json"


class BadCheckpoint(ValueError):
    """A checkpoint that cannot be resumed (missing, corrupt, from another run)."""


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def save(state: ReachState, world, directory: Path, context: dict) -> None:
    """Write ``state`` (and the world's snapshot) to ``directory``; ``context`` is kept as is."""
    directory.mkdir(parents=True, exist_ok=True)
    arrays = {
        **{f"{state.config.learner}_{k}": v for k, v in state.msom.arrays().items()},
        "pattern": state.pattern,
        "epoch": state.epoch,
        "attempts": state.attempts,
        "reward": state.reward,
        "tried": state.tried,
        "history_attempts": state.history_attempts,
        "history_reward": state.history_reward,
        "uniform_buffer": state.uniforms.buffer,
        "uniform_position": state.uniforms.position,
    }
    for prefix, net in (("gen", state.generator.net), ("actor", state.actor), ("critic", state.critic)):
        arrays.update({f"{prefix}_{k}": v.numpy() for k, v in net.tensors().items()})
    if state.frozen:
        arrays.update({"previous": state.cache.previous, "g": state.g, "start_g": state.start_g})
    arrays.update({f"world_{k}": v for k, v in world.snapshot().items()})
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    blob = buffer.getvalue()
    meta = {
        "format": FORMAT,
        "arrays_sha256": hashlib.sha256(blob).hexdigest(),
        "config": dataclasses.asdict(state.config),
        "seeds": state.seeds,
        "frozen": state.frozen,
        "rng_explore": [r.bit_generator.state for r in state.rngs_explore],
        "rng_rl": [r.bit_generator.state for r in state.rngs_rl],
        "context": context,
    }
    _atomic_write(directory / ARRAYS, blob)
    _atomic_write(directory / META, json.dumps(meta).encode())


def read_meta(directory: Path) -> dict:
    path = Path(directory) / META
    try:
        meta = json.loads(path.read_text())
    except FileNotFoundError:
        raise BadCheckpoint(f"{directory}: no checkpoint here ({META} is missing)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadCheckpoint(f"{path}: not a readable checkpoint ({e})") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise BadCheckpoint(f"{path}: not a {FORMAT} file")
    return meta


def config_of(meta: dict) -> ReachConfig:
    c = dict(meta["config"])
    c["msom"] = MSOMConfig(**c["msom"])
    if "hopfield" in c:
        c["hopfield"] = HopfieldConfig(**c["hopfield"])
    if "clone" in c:
        c["clone"] = CloneConfig(**c["clone"])
    c["generator"] = GeneratorConfig(**c["generator"])
    return ReachConfig(**c)


def load_into(state: ReachState, world, directory: Path) -> None:
    """Fill a fresh ``state`` (built for the same world, seeds and config) from ``directory``."""
    meta = read_meta(directory)
    path = Path(directory) / ARRAYS
    try:
        blob = path.read_bytes()
    except OSError as e:
        raise BadCheckpoint(f"{path}: cannot read the arrays ({e})") from e
    if hashlib.sha256(blob).hexdigest() != meta["arrays_sha256"]:
        raise BadCheckpoint(f"{path}: the arrays do not match {META} (a half-written or mixed checkpoint)")
    if meta["seeds"] != state.seeds:
        raise BadCheckpoint(f"{directory}: a checkpoint of seeds {meta['seeds']}, not {state.seeds}")
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        prefix = f"{state.config.learner}_"
        mine = {k.removeprefix(prefix): v for k, v in arrays.items() if k.startswith(prefix)}
        if set(mine) != set(state.msom.arrays()):
            raise BadCheckpoint(f"{path}: no {state.config.learner} learner in this checkpoint")
        state.msom.load(mine)
        for name in ("pattern", "epoch", "attempts", "reward", "tried", "history_attempts", "history_reward"):
            current = getattr(state, name)
            if arrays[name].shape != current.shape:
                raise BadCheckpoint(f"{path}: '{name}' has shape {arrays[name].shape}, expected {current.shape}")
            current[...] = arrays[name]
        for prefix, net in (("gen", state.generator.net), ("actor", state.actor), ("critic", state.critic)):
            net.load({k: arrays[f"{prefix}_{k}"] for k in ("w1", "b1", "w2", "b2")})
        world.restore({k.removeprefix("world_"): v for k, v in arrays.items() if k.startswith("world_")})
    except (KeyError, ValueError) as e:
        if isinstance(e, BadCheckpoint):
            raise
        raise BadCheckpoint(f"{path}: malformed checkpoint ({type(e).__name__}: {e})") from e
    for rng, st in zip(state.rngs_explore, meta["rng_explore"], strict=True):
        rng.bit_generator.state = st
    for rng, st in zip(state.rngs_rl, meta["rng_rl"], strict=True):
        rng.bit_generator.state = st
    if "uniform_buffer" in arrays:  # draws already taken from rngs_rl but not yet used
        state.uniforms.buffer[...] = arrays["uniform_buffer"]
        state.uniforms.position[...] = arrays["uniform_position"]
    if meta["frozen"]:
        state.msom.learning = state.generator.learning = False
        build_frozen(state)
        state.cache.previous[...] = arrays["previous"]
        state.g[...] = arrays["g"]
        state.start_g[...] = arrays["start_g"]
