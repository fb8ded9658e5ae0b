"""Checkpoint folders: a run's state as plain arrays (``checkpoint.npz``, never pickled) and
its facts (``checkpoint.json``), both written atomically.

The arrays are the learner's (``learning.checkpoint``) and the world's own snapshot; the JSON
holds the facts beside them (configuration, seeds, random generators' states, the run's
specification and context) and the SHA-256 of the arrays, so that a half-written or
mismatched pair is refused by name.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np

from haptics.files import atomic_write
from learning.checkpoint import BadCheckpoint

ARRAYS = "checkpoint.npz"
META = "checkpoint.json"
WORLD_PREFIX = "world_"
"""The world's snapshot sits beside the learner's arrays under this prefix."""


class Checkpoint:
    """The checkpoint folder of one run."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)

    @property
    def meta_path(self) -> Path:
        return self.directory / META

    def exists(self) -> bool:
        return self.meta_path.exists()

    def write(self, arrays: dict[str, np.ndarray], facts: dict, world) -> None:
        """Save the learner's ``arrays`` and ``facts`` with ``world``'s snapshot (arrays first:
        the JSON that names them is written last)."""
        everything = {**arrays, **{f"{WORLD_PREFIX}{k}": v for k, v in world.snapshot().items()}}
        buffer = io.BytesIO()
        np.savez(buffer, **everything)
        blob = buffer.getvalue()
        atomic_write(self.directory / ARRAYS, blob)
        atomic_write(self.meta_path, json.dumps({**facts, "arrays_sha256": hashlib.sha256(blob).hexdigest()}))

    def facts(self) -> dict:
        """The JSON half, read and checked."""
        try:
            facts = json.loads(self.meta_path.read_text())
        except FileNotFoundError:
            raise BadCheckpoint(f"{self.directory}: no checkpoint here ({META} is missing)") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise BadCheckpoint(f"{self.meta_path}: not a readable checkpoint ({e})") from e
        if not isinstance(facts, dict) or "format" not in facts or "arrays_sha256" not in facts:
            raise BadCheckpoint(f"{self.meta_path}: not a checkpoint file")
        return facts

    def read(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict]:
        """``(learner arrays, world snapshot, facts)``; raises ``BadCheckpoint`` naming what is wrong."""
        facts = self.facts()
        path = self.directory / ARRAYS
        try:
            blob = path.read_bytes()
        except OSError as e:
            raise BadCheckpoint(f"{path}: cannot read the arrays ({e})") from e
        if hashlib.sha256(blob).hexdigest() != facts["arrays_sha256"]:
            raise BadCheckpoint(f"{path}: the arrays do not match {META} (a half-written or mixed checkpoint)")
        try:
            with np.load(io.BytesIO(blob), allow_pickle=False) as data:
                everything = {k: data[k] for k in data.files}
        except ValueError as e:
            raise BadCheckpoint(f"{path}: unreadable arrays ({e})") from e
        world = {k.removeprefix(WORLD_PREFIX): v for k, v in everything.items() if k.startswith(WORLD_PREFIX)}
        arrays = {k: v for k, v in everything.items() if not k.startswith(WORLD_PREFIX)}
        return arrays, world, facts

    def remove(self) -> None:
        """Delete the checkpoint (a finished run's), and its folder if nothing else is in it."""
        for name in (ARRAYS, META):
            (self.directory / name).unlink(missing_ok=True)
        if self.directory.is_dir() and not any(self.directory.iterdir()):
            self.directory.rmdir()
