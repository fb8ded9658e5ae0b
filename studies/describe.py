"""What the project makes of an object: the reference state graph (``haptics graph``) and
what will be done with a mesh file (``haptics mesh-info``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from haptics.objects.box import Box
from haptics.objects.mesh import CELL_METRES, MeshRead, read_mesh
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube
from haptics.objects.primitives import PRIMITIVE_TOLERANCE
from haptics.objects.repair import DEFAULT_LEVEL
from haptics.physics.surface import SurfaceHands
from haptics.rules.hands import ArticulatedRules, rules_for
from haptics.rules.table import compile_rules
from haptics.worlds.physical import NowhereToRest, nowhere_message


def graph_summary(obj: Box, hand: str, progress: Callable[[int], None] | None = None) -> dict:
    """The reference state graph reachable from the RL start, as ``haptics graph --json`` prints
    it; ``progress`` is told of every thousand states found (a large box has hundreds of thousands)."""
    table = compile_rules(rules_for(hand, obj), progress=progress)
    names = table.actions.names
    transitions = [
        [s, names[a], int(table.next[s, a])]
        for s in range(table.n_states)
        for a in range(len(names))
        if table.next[s, a] >= 0
    ]
    return {
        "object": obj.name,
        "hand": hand,
        "actions": list(names),
        "states": [table.describe_state(s) for s in range(table.n_states)],
        "transitions": transitions,
        "locations": [{"id": loc.id, "face": loc.face, "u": loc.u, "v": loc.v} for loc in obj.locations],
        "geodesic": obj.geodesic().tolist(),
        "start": table.start,
        "goal": table.goal,
        "shortest": [names[a] for a in table.shortest_to_goal()],
    }


@dataclasses.dataclass
class MeshReport:
    """What the project will do with a mesh (``haptics mesh-info``)."""

    path: str
    vertices: int
    faces: int
    """Of the file (vertices welded)."""
    watertight: str
    """``yes`` (as read) or ``repaired``."""
    cells_per_unit: float
    """Scale from the file's units to cells."""
    size_cells: tuple[float, float, float]
    kind: str
    """``box``, ``polycube`` or ``curved``."""
    cells: int | None
    """Unit cells (None for a curved object)."""
    convex: bool
    collision: str
    """How MuJoCo collides it."""
    locations: int
    """Unit squares, or a curved object's patches."""
    reachable_locations: int
    """Squares the palm/finger hand can touch from the RL start (reference rules); on a curved
    object, patches on which the palm, put down by MuJoCo, rests (of ``rest_tried``)."""
    states: int | None
    """Hand states reachable from the RL start (None for a curved object: its states are continuous)."""
    symmetries: int
    """Proper rotations mapping the object onto itself (on a curved object: axis-aligned ones)."""
    symmetry_note: str = ""
    source: str = "mesh"
    """What the file held: ``mesh``, ``scene of N mesh nodes``, ``MJCF model: ...``."""
    scale_from: str = ""
    """How the scale was chosen: ``metres``, ``fitted``, ``own grid``, ``--scale``, ``--units cm``."""
    size_cm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The object's physical size in the scene (a cell is 5 cm)."""
    repairs: list[dict] = dataclasses.field(default_factory=list)
    """Each repair step that changed something: name, detail, deviation (cells), volume_change."""
    deviation: float = 0.0
    """Largest distance, in cells, a repair moved the surface from the file's."""
    pieces: int = 1
    """Separate objects in the file (``--piece`` chose one when more)."""
    parts: int = 1
    """Convex parts MuJoCo collides it as (boxes: geoms)."""
    final_faces: int = 0
    """Faces of the surface the object is made of (after repair)."""
    rest_tried: int = 0
    """Patches the palm was put down on to count ``reachable_locations`` (curved objects: all, or
    an even sample of ``REST_SAMPLE`` when there are more)."""
    rest_middles: bool = True
    """The count is of patches on whose middle the palm rests (else, where it rests anywhere on
    them: on none of their middles)."""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def mesh_info(
    path: str | Path,
    scale: float | None = None,
    units: str | None = None,
    repair: str = DEFAULT_LEVEL,
    piece: int | None = None,
) -> MeshReport:
    """Everything ``haptics mesh-info`` prints about a mesh file."""
    path = Path(path)
    read = read_mesh(path, scale, units, repair, piece)
    return describe_read(read)


def describe_read(read: MeshRead) -> MeshReport:
    """The report of a mesh file already read (``haptics.objects.mesh.read_mesh``)."""
    obj = read.obj
    common = dict(
        path=str(read.path),
        vertices=len(read.file.vertices),
        faces=len(read.file.faces),
        watertight=read.watertight,
        cells_per_unit=read.cells_per_unit,
        size_cells=tuple(round(float(x), 3) for x in obj.size),
        locations=obj.n_locations,
        source=read.source,
        scale_from=read.scale_from,
        size_cm=tuple(round(float(x) * CELL_METRES * 100, 1) for x in obj.size),
        repairs=[s.as_dict() for s in read.steps],
        deviation=read.deviation,
        pieces=read.pieces,
        final_faces=len(read.mesh.faces),
    )
    if isinstance(obj, PatchedMesh):
        parts = obj.collision_parts()
        sym = obj.symmetry()
        resting, tried, middles = _resting_patches(obj)
        note = "a sphere: without landmarks every patch is one orbit" if sym.sphere else ""
        if not sym.sphere and sym.kept < sym.mesh_rotations:
            note = f"{sym.kept} of them map the patches onto themselves (the ceiling counts those)"
        return MeshReport(
            **common,
            kind="curved",
            cells=None,
            convex=parts.convex,
            collision=_collision(parts, obj.collision_primitives()),
            parts=len(parts.parts),
            reachable_locations=resting,
            rest_tried=tried,
            rest_middles=middles,
            states=None,
            symmetries=sym.mesh_rotations,
            symmetry_note=note,
        )
    table = compile_rules(ArticulatedRules(obj))
    kind = "box" if not isinstance(obj, Polycube) else "polycube"
    n_cells = obj.size[0] * obj.size[1] * obj.size[2] if kind == "box" else len(obj.cells)
    convex = kind == "box"
    return MeshReport(
        **common,
        kind=kind,
        cells=n_cells,
        convex=convex,
        collision="one mesh geom (convex: its hull is exact)" if convex else f"{n_cells} box geoms, one per cell",
        parts=1 if convex else n_cells,
        reachable_locations=len(set(table.location.tolist())),
        states=table.n_states,
        symmetries=len(obj.rotations()),
    )


REST_SAMPLE = 200
"""Most patches ``mesh-info`` puts the palm down on to count where it rests (spread evenly over
the patches' numbers); an object with more is sampled. Each try settles the physics (about 2 to
25 ms, the more the more parts)."""


def _collision(parts, shapes) -> str:
    """What a curved object collides as, in words: its parts, and those that are MuJoCo's
    spheres or capsules (the scene's default; boxes stay meshes)."""
    round_ = [p.kind for p in shapes if p is not None and p.kind != "box"]
    if not round_:
        return parts.describe()
    if parts.convex:
        return f"one {round_[0]} geom (convex: its hull is exact, and a {round_[0]} within {PRIMITIVE_TOLERANCE} cells)"
    counts = ", ".join(f"{round_.count(k)} {k}s" for k in sorted(set(round_)))
    return f"{parts.describe()}; of them {counts} (within {PRIMITIVE_TOLERANCE} cells), as primitive geoms"


def _resting_patches(obj) -> tuple[int, int, bool]:
    """``(resting, tried, middles)``: of up to ``REST_SAMPLE`` patches, those on whose middle a palm
    put down rests, at one of four headings (``middles``): the test of a world's reset
    (``SurfaceHands.rest_at``), where it draws a patch at random. Where none of their middles does,
    the patches on which it rests anywhere (every spot of each), as a world searches before it
    gives up (``middles`` False); none at all: the object is refused, as the world would refuse it."""
    hands = SurfaceHands(obj, [[]])
    n = obj.n_locations
    tried = np.unique(np.linspace(0, n - 1, min(n, REST_SAMPLE)).round().astype(int))
    resting = sum(hands.rest_at(0, int(p), spots=1) is not None for p in tried)
    if resting:
        return resting, len(tried), True
    resting = sum(hands.rest_at(0, int(p)) is not None for p in tried)
    if resting == 0 and hands.first_rest(0, np.setdiff1d(np.arange(n), tried)) is None:
        raise NowhereToRest(nowhere_message(obj))
    return resting, len(tried), False
