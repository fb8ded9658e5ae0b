"""The versions a result or a recording was made with."""

from __future__ import annotations

import importlib.metadata
import platform

PACKAGES = ("haptic-exploration", "numpy", "scipy", "torch", "mujoco", "dm-control", "trimesh", "rerun-sdk")
"""Packages whose versions every result and recording records."""


def versions() -> dict[str, str | None]:
    """Python's version and each of ``PACKAGES``' (None where one is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out
