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


def _existing(path: Path) -> Path:
    """The nearest of ``path`` and its ancestors that exists."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(".")


def _can_write_in(folder: Path, what: str, path: Path) -> None:
    """Raise ``BadOutputPath`` unless the project could make ``folder`` (if missing) and write in it."""
    base = _existing(folder)
    if not base.is_dir():
        raise BadOutputPath(f"cannot write the {what} {path}: {base} is a file, not a folder")
    if base == folder:  # a real probe: a file made and removed again
        try:
            fd, probe = tempfile.mkstemp(dir=folder, prefix=".", suffix=".probe")
            os.close(fd)
            os.unlink(probe)
        except OSError as e:
            raise BadOutputPath(f"cannot write the {what} {path}: {e.strerror or e}") from e
    else:  # made and removed again: the first missing folder on the way
        first = next(p for p in (folder, *folder.parents) if p.parent == base)
        try:
            first.mkdir()
            first.rmdir()
        except OSError as e:
            raise BadOutputPath(f"cannot write the {what} {path}: {e.strerror or e}") from e


def check_writable(path: Path, what: str = "output") -> Path:
    """``path`` if a file can be written there; raises ``BadOutputPath`` naming the problem
    otherwise. Nothing is made: a run checks its outputs with this before it starts (so that a
    long run never ends by losing its result, and a refused one leaves nothing behind); the
    writer makes the folders when it writes."""
    path = Path(path)
    if path.is_dir():
        raise BadOutputPath(f"the {what} {path} is a directory; give a file name")
    _can_write_in(path.parent, what, path)
    return path


def check_directory(path: Path, what: str = "output folder") -> Path:
    """``path`` as a folder a run can write into (not made: its writer makes it); raises
    ``BadOutputPath``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BadOutputPath(f"the {what} {path} is a file; give a folder")
    try:
        _can_write_in(path, what, path)
    except BadOutputPath as e:
        raise BadOutputPath(str(e).replace(f"cannot write the {what}", f"cannot write to the {what}", 1)) from None
    return path
