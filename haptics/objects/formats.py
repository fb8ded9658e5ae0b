"""Reading mesh files as users have them: OBJ (materials and textures ignored), STL (ASCII and
binary), PLY, OFF, GLB/glTF scenes of several nodes (their transforms applied) through trimesh,
and MuJoCo object models (an MJCF file whose body holds a visual mesh and collision geoms)
through MuJoCo itself.

What comes out is geometry only: vertices and triangles in the file's units, and, for an
MJCF model, the convex parts it collides as, in the same frame. Nothing is repaired here
(``haptics.objects.repair`` does that, step by step, with a report).
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from haptics.objects.box import BadObject

TRIMESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb", ".gltf", ".off")
MJCF_SUFFIXES = (".xml", ".mjcf")
SUFFIXES = TRIMESH_SUFFIXES + MJCF_SUFFIXES
MAX_READ_FACES = 5_000_000
"""Files with more triangles than this are refused before any work (the decimator would
take minutes); anything below is decimated to the object's face budget."""


class BadMesh(BadObject):
    """A mesh file that cannot be made an object; the message names the file and the problem."""


@dataclasses.dataclass
class Geometry:
    """A file's triangles, in its own units."""

    vertices: np.ndarray
    """``[v, 3]`` float64."""
    faces: np.ndarray
    """``[f, 3]`` int64."""
    parts: list[tuple[np.ndarray, np.ndarray]] | None = None
    """The convex parts an MJCF model collides as (each part's hull is what MuJoCo collides);
    None for a plain mesh file (the parts are then worked out)."""
    source: str = ""
    """What was read: ``mesh``, ``scene of N nodes`` or ``MJCF model: ...``."""


def read_geometry(path: Path) -> Geometry:
    """The geometry of ``path``, or ``BadMesh`` naming what is wrong with it."""
    if not path.is_file():
        raise BadMesh(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in MJCF_SUFFIXES:
        return _read_mjcf(path)
    if suffix not in TRIMESH_SUFFIXES:
        raise BadMesh(f"{path}: not a mesh file (expected one of {', '.join(SUFFIXES)})")
    return _read_trimesh(path)


def _read_trimesh(path: Path) -> Geometry:
    import trimesh

    try:
        loaded = trimesh.load(str(path), process=False)
    except Exception as e:  # trimesh raises many kinds of errors for files it cannot parse
        raise BadMesh(f"{path}: cannot read the mesh ({type(e).__name__}: {e})") from e
    source = "mesh"
    if isinstance(loaded, trimesh.Scene):
        graph = loaded.graph
        nodes = [n for n in graph.nodes_geometry if isinstance(loaded.geometry[graph[n][1]], trimesh.Trimesh)]
        source = f"scene of {len(nodes)} mesh nodes" if len(nodes) != 1 else "mesh"
        meshes = []
        for node in nodes:
            transform, name = loaded.graph[node]
            mesh = loaded.geometry[name].copy()
            mesh.apply_transform(transform)
            meshes.append(mesh)
        if not meshes:
            raise BadMesh(f"{path}: the mesh is empty (the file holds no triangles)")
        loaded = trimesh.util.concatenate(meshes)
    if not isinstance(loaded, trimesh.Trimesh):
        raise BadMesh(f"{path}: the file holds no triangle mesh (a {type(loaded).__name__})")
    return _checked(path, np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces), source)


def _checked(path: Path, vertices: np.ndarray, faces: np.ndarray, source: str, parts=None) -> Geometry:
    if len(faces) == 0 or len(vertices) == 0:
        raise BadMesh(f"{path}: the mesh is empty (no faces)")
    if len(faces) > MAX_READ_FACES:
        raise BadMesh(f"{path}: {len(faces)} faces, more than the {MAX_READ_FACES} this reads; simplify it first")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise BadMesh(f"{path}: {bad} vertices have NaN or infinite coordinates")
    faces = np.asarray(faces, dtype=np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise BadMesh(f"{path}: faces refer to vertices that do not exist")
    return Geometry(vertices, faces, parts, source)


# -- MuJoCo object models -----------------------------------------------------------------------


def _read_mjcf(path: Path) -> Geometry:
    """An MJCF object model: its visual mesh geoms (``contype=conaffinity=0``) are the surface;
    its collision geoms are the parts it collides as. A model with no visual mesh uses its
    collision meshes as the surface too. Materials and textures are dropped before MuJoCo
    compiles it (the hand feels no colour), so a model whose textures are missing still reads."""
    import mujoco

    try:
        ET.parse(path)
    except ET.ParseError as e:
        raise BadMesh(f"{path}: not an XML file ({e})") from e
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        for geom in spec.geoms:
            geom.material = ""
        for material in list(spec.materials):
            spec.delete(material)
        for texture in list(spec.textures):
            spec.delete(texture)
        model = spec.compile()
    except Exception as e:  # MuJoCo reports every problem of a model as one exception
        raise BadMesh(f"{path}: MuJoCo cannot read the model ({str(e).strip().splitlines()[0]})") from e
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    visual, collision = [], []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:
            continue  # the world body's geoms (a floor) are not the object
        shape = _geom_shape(model, g)
        if shape is None:
            continue
        v, f = shape
        v = v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        collides = model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0
        (collision if collides else visual).append((v, f))
    if not collision and not visual:
        raise BadMesh(f"{path}: the model has no geoms outside the world body")
    surface = [(v, f) for v, f in visual if len(f) > 0] or collision
    vertices, faces = _concatenate(surface)
    parts = [(v, f) for v, f in collision] or None
    source = f"MJCF model: {len(visual)} visual geoms, {len(collision)} collision geoms"
    return _checked(path, vertices, faces, source, parts)


def _geom_shape(model, g: int) -> tuple[np.ndarray, np.ndarray] | None:
    """A geom's triangles in its own frame, or None for a geom type that is not a solid."""
    import mujoco
    import trimesh

    kind, size = model.geom_type[g], model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        m = model.geom_dataid[g]
        va, vn = model.mesh_vertadr[m], model.mesh_vertnum[m]
        fa, fn = model.mesh_faceadr[m], model.mesh_facenum[m]
        return model.mesh_vert[va : va + vn].astype(np.float64), model.mesh_face[fa : fa + fn].astype(np.int64)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(height=2 * size[1], radius=size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        mesh.apply_scale(size)
    else:
        return None  # planes, height fields, lines: not part of a solid object
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def _concatenate(pieces: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    offsets = np.cumsum([0] + [len(v) for v, _ in pieces])
    vertices = np.concatenate([v for v, _ in pieces])
    faces = np.concatenate([f + o for (_, f), o in zip(pieces, offsets, strict=False)])
    return vertices, faces
