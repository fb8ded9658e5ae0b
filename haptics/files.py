"""Files the project writes: the cache folder, atomic writes, and output paths checked before a run."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

CACHE_ENV = "HAPTICS_CACHE"
"""Environment variable naming the cache folder (default ``~/.cache/haptic-exploration``, or
``$XDG_CACHE_HOME/haptic-exploration`` where that is set)."""


class BadOutputPath(ValueError):
    """An output that cannot be written where it was asked for (a folder, a read-only place...)."""


def cache_dir(kind: str) -> Path:
    """The cache folder of one kind of artefact (``tables``, ``coacd``, ``kernels``)."""
    root = os.environ.get(CACHE_ENV)
    if not root:
        root = str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "haptic-exploration")
    return Path(root) / kind


def atomic_write(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` so that a reader never sees half a file and a failure keeps
    the old one: written to a temporary file beside it, then renamed over it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def check_writable(path: Path, what: str = "output") -> Path:
    """``path`` if a file can be written there (its folder is made); raises ``BadOutputPath``
    naming the problem otherwise. Nothing is left behind: a run checks its outputs with this
    before it starts, so that a long run never ends by losing its result."""
    path = Path(path)
    if path.is_dir():
        raise BadOutputPath(f"the {what} {path} is a directory; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise BadOutputPath(f"cannot write the {what} {path}: {e.strerror or e}") from e
    return path


def check_directory(path: Path, what: str = "output folder") -> Path:
    """``path`` as a folder a run can write into (made if missing); raises ``BadOutputPath``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BadOutputPath(f"the {what} {path} is a file; give a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise BadOutputPath(f"cannot write to the {what} {path}: {e.strerror or e}") from e
    return path
