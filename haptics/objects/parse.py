"""Objects by name: ``cube``, ``cuboid``, ``XxYxZ``, or a mesh file."""

from __future__ import annotations

import re

from haptics.objects.box import BadObject, Box
from haptics.objects.mesh import is_mesh_path, load_object
from haptics.objects.patches import PatchedMesh
from haptics.objects.repair import DEFAULT_LEVEL

NAMED_OBJECTS: dict[str, tuple[int, int, int]] = {"cube": (2, 2, 2), "cuboid": (3, 2, 1)}
"""The paper's two objects, in unit cells."""

_SIZE_PATTERN = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_object(
    spec: str,
    scale: float | None = None,
    units: str | None = None,
    repair: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> Box | PatchedMesh:
    """A box from ``"cube"``, ``"cuboid"`` or ``"XxYxZ"`` (positive integers), or the object of
    a mesh file (``haptics.objects.mesh.load_object``; ``scale``, ``units``, ``repair`` and
    ``piece`` apply to meshes)."""
    key = spec.strip().lower()
    if key in NAMED_OBJECTS:
        return Box(NAMED_OBJECTS[key])
    match = _SIZE_PATTERN.match(key)
    if match:
        return Box(tuple(int(g) for g in match.groups()))
    if is_mesh_path(spec):
        return load_object(spec, scale, units, repair, piece)
    names = ", ".join(NAMED_OBJECTS)
    raise BadObject(f"unknown object {spec!r}: give one of {names}, a size like 3x2x1 or a mesh file")
