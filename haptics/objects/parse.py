"""Objects by name: ``cube``, ``cuboid``, ``XxYxZ``, a named polycube (``L``, ``T``, ``U``,
``stairs``), or a mesh file."""

from __future__ import annotations

import re

from haptics.objects.box import BadObject, Box
from haptics.objects.mesh import is_mesh_path, load_object
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube
from haptics.objects.repair import DEFAULT_LEVEL

NAMED_OBJECTS: dict[str, tuple[int, int, int]] = {"cube": (2, 2, 2), "cuboid": (3, 2, 1)}
"""The paper's two objects, in unit cells."""

NAMED_POLYCUBES: dict[str, list[tuple[int, int, int]]] = {
    "L": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (0, 0, 2)],
    "T": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1), (1, 0, 2)],
    "U": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (2, 0, 1)],
    "stairs": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1), (2, 0, 1), (2, 0, 2)],
    "L4": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1)],
    "T4": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)],
    "P": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1), (2, 0, 1)],
}
"""Small polycubes, one cell deep, by name (any case): cells as ``Polycube`` takes them. ``L4``
is the L without its top cell, ``T4`` the T without its top cell, ``P`` the stairs without
theirs: objects that differ by one cell (the similar set of ``haptics identify``)."""

MAX_SQUARES = 20_000
"""The most unit squares of surface a box may have: on larger ones the reference rules, the
state graph and the learners' hit maps take minutes to build before the first step (a mesh's
patches have their own bound, ``haptics.objects.mesh.MAX_PATCHES``)."""

_SIZE_PATTERN = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_object(
    spec: str,
    scale: float | None = None,
    units: str | None = None,
    repair: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> Box | PatchedMesh:
    """A box from ``"cube"``, ``"cuboid"`` or ``"XxYxZ"`` (positive integers), a polycube of
    ``NAMED_POLYCUBES``, or the object of a mesh file (``haptics.objects.mesh.load_object``;
    ``scale``, ``units``, ``repair`` and ``piece`` apply to meshes)."""
    key = spec.strip().lower()
    if key in NAMED_OBJECTS:
        return Box(NAMED_OBJECTS[key])
    polycubes = {name.lower(): name for name in NAMED_POLYCUBES}
    if key in polycubes:
        return Polycube(NAMED_POLYCUBES[polycubes[key]], name=polycubes[key])
    match = _SIZE_PATTERN.match(key)
    if match:
        size = tuple(int(g) for g in match.groups())
        a, b, c = size
        squares = 2 * (a * b + b * c + c * a)
        if min(size) >= 1 and squares > MAX_SQUARES:
            raise BadObject(
                f"a {a}x{b}x{c} box has {squares:_} unit squares of surface, more than the {MAX_SQUARES:_} "
                "an object may have (the hand's rules and state graph would take minutes to build before "
                "the first step); give a smaller box".replace("_", " ")
            )
        return Box(size)
    if is_mesh_path(spec):
        return load_object(spec, scale, units, repair, piece)
    names = ", ".join([*NAMED_OBJECTS, *NAMED_POLYCUBES])
    raise BadObject(f"unknown object {spec!r}: give one of {names}, a size like 3x2x1 or a mesh file")
