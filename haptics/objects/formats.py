"""Reading mesh files as users have them: OBJ (materials and textures ignored), STL (ASCII and
binary), PLY, OFF, GLB/glTF scenes of several nodes (their transforms applied) through trimesh,
and object models (an MJCF file whose body holds a visual mesh and collision geoms, or a URDF
robot description of an object, as pybullet ships them) through MuJoCo itself.

What comes out is geometry only: vertices and triangles in the file's units (metres for a model),
and, for an MJCF model, the convex parts it collides as, in the same frame, with the union of
its collision geoms as the surface to use where the visual one is unusable. Nothing is repaired
here (``haptics.objects.repair`` does that, step by step, with a report).
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from haptics.objects.box import BadObject

TRIMESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb", ".gltf", ".off")
MJCF_SUFFIXES = (".xml", ".mjcf")
URDF_SUFFIXES = (".urdf",)
MODEL_SUFFIXES = MJCF_SUFFIXES + URDF_SUFFIXES
"""Object models: their lengths are metres (MuJoCo's unit, and URDF's), whatever their size."""
SUFFIXES = TRIMESH_SUFFIXES + MODEL_SUFFIXES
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
    None for a plain mesh file or a URDF (the parts are then worked out)."""
    source: str = ""
    """What was read: ``mesh``, ``scene of N nodes``, ``MJCF model: ...`` or ``URDF model: ...``."""
    model: bool = False
    """An object model (MJCF, URDF): its lengths are metres."""
    fallback: tuple[np.ndarray, np.ndarray] | None = None
    """An MJCF model's collision geoms as one triangle soup: the surface where its visual mesh
    cannot be made one (None when the visual surface is the collision geoms already)."""


def read_geometry(path: Path) -> Geometry:
    """The geometry of ``path``, or ``BadMesh`` naming what is wrong with it."""
    if path.is_dir():
        raise BadMesh(f"{path}: a folder, not a mesh file")
    if not path.is_file():
        raise BadMesh(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in MJCF_SUFFIXES:
        return _read_mjcf(path)
    if suffix in URDF_SUFFIXES:
        return _read_urdf(path)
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


MAX_COORDINATE = 1e9
"""The largest coordinate a mesh file may hold (in its own units: 1 000 km in millimetres)."""


def _checked(
    path: Path, vertices: np.ndarray, faces: np.ndarray, source: str, parts=None, model=False, fallback=None
) -> Geometry:
    if len(faces) == 0 or len(vertices) == 0:
        raise BadMesh(f"{path}: the mesh is empty (no faces)")
    if len(faces) > MAX_READ_FACES:
        raise BadMesh(f"{path}: {len(faces)} faces, more than the {MAX_READ_FACES} this reads; simplify it first")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise BadMesh(f"{path}: {bad} vertices have NaN or infinite coordinates")
    largest = float(np.abs(vertices).max())
    if largest > MAX_COORDINATE:
        raise BadMesh(
            f"{path}: coordinates as large as {largest:.3g} file units, where no unit (m, cm, mm, in) makes an "
            "object a hand can hold, and arithmetic on them loses its precision; rescale the file"
        )
    faces = np.asarray(faces, dtype=np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise BadMesh(f"{path}: faces refer to vertices that do not exist")
    return Geometry(vertices, faces, parts, source, model, fallback)


# -- object models (MJCF, URDF) ----------------------------------------------------------------


def _read_mjcf(path: Path) -> Geometry:
    """An MJCF object model: its visual mesh geoms (``contype=conaffinity=0``) are the surface;
    its collision geoms are the parts it collides as, and their union the surface where the
    visual one is unusable. A model with no visual mesh uses its collision geoms as the surface.
    Materials and textures are dropped before MuJoCo compiles it (the hand feels no colour), so a
    model whose textures are missing still reads."""
    import mujoco

    _parse_xml(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as e:  # MuJoCo reports every problem of a model as one exception
        raise BadMesh(f"{path}: MuJoCo cannot read the model ({_first_line(e)})") from e
    visual, collision = _model_geoms(path, spec, folder=path.parent)
    if not collision and not visual:
        raise BadMesh(f"{path}: the model has no geoms outside the world body")
    surface = [(v, f) for v, f in visual if len(f) > 0] or collision
    vertices, faces = _concatenate(surface)
    parts = [(v, f) for v, f in collision] or None
    fallback = _concatenate(collision) if collision and surface is not collision else None
    source = f"MJCF model: {plural(len(visual), 'visual geom')}, {plural(len(collision), 'collision geom')}"
    return _checked(path, vertices, faces, source, parts, model=True, fallback=fallback)


def _read_urdf(path: Path) -> Geometry:
    """A URDF object (a robot description of one link or a few, as pybullet ships its objects),
    compiled by MuJoCo's URDF reader with its visual geoms kept: their meshes, at the scales the
    file gives, are the surface (the collision ones where there are none). Its collision geoms are
    not taken as the parts: pybullet splits a collision OBJ into one hull per object in it, where
    MuJoCo would collide the whole file as one hull, so the parts are worked out from the surface."""
    import mujoco

    root = _parse_xml(path).getroot()
    if root.tag != "robot":
        raise BadMesh(f"{path}: not a URDF file (its root element is <{root.tag}>, not <robot>)")
    for old in root.findall("mujoco"):
        root.remove(old)
    for link in root.iter("link"):  # pybullet's inertias are often ones MuJoCo refuses (a zero moment)
        for inertial in link.findall("inertial"):
            link.remove(inertial)
    extension = ET.SubElement(root, "mujoco")
    folder = str(path.resolve().parent) + "/"
    # the inertias from the geoms: the object's inertia plays no part here.
    ET.SubElement(
        extension, "compiler", discardvisual="false", strippath="false", meshdir=folder, inertiafromgeom="true"
    )
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    except Exception as e:
        raise BadMesh(f"{path}: MuJoCo cannot read the URDF ({_first_line(e)})") from e
    visual, collision = _model_geoms(path, spec, folder=path.parent, world=True)
    if not collision and not visual:
        raise BadMesh(f"{path}: the URDF has no geometry")
    surface = [(v, f) for v, f in visual if len(f) > 0] or collision
    vertices, faces = _concatenate(surface)
    source = f"URDF model: {plural(len(visual), 'visual geom')}, {plural(len(collision), 'collision geom')}"
    return _checked(path, vertices, faces, source, None, model=True)


def _parse_xml(path: Path) -> ET.ElementTree:
    try:
        return ET.parse(path)
    except ET.ParseError as e:
        raise BadMesh(f"{path}: not an XML file ({e})") from e


def _first_line(e: Exception) -> str:
    lines = str(e).strip().splitlines()
    return lines[0] if lines else type(e).__name__


def _model_geoms(path: Path, spec, folder: Path, world: bool = False) -> tuple[list, list]:
    """``(visual, collision)`` triangles of a model's geoms, in the world frame at its rest pose;
    the world body's geoms (an MJCF's floor) only with ``world`` (a URDF's fixed base link is
    fused into the world body). Materials and textures are dropped first; a mesh MuJoCo cannot
    weigh (too thin for a volume) is weighed as a shell: the object's inertia plays no part here.

    A collision mesh is what MuJoCo made of it (it collides as that, its hull); a visual mesh in a
    file trimesh reads is read whole by trimesh (MuJoCo's OBJ reader keeps the first of several
    objects in a file: a teddy of 15 hulls would be one hull), carried into the geom's frame as
    MuJoCo carried its own copy (``mesh_scale``, then ``mesh_pos`` and ``mesh_quat``)."""
    import mujoco

    for geom in spec.geoms:
        geom.material = ""
    for site in spec.sites:
        site.material = ""
    for material in list(spec.materials):
        spec.delete(material)
    for texture in list(spec.textures):
        spec.delete(texture)
    try:
        model = spec.compile()
    except Exception as first:
        for mesh in spec.meshes:
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        try:
            model = spec.compile()
        except Exception:
            raise BadMesh(f"{path}: MuJoCo cannot read the model ({_first_line(first)})") from first
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    visual, collision = [], []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 and not world:
            continue  # the world body's geoms (a floor) are not the object
        collides = model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0
        shape = None if collides else _whole_mesh(model, spec, g, folder)
        shape = shape or _geom_shape(model, g)
        if shape is None:
            continue
        v, f = shape
        v = v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        (collision if collides else visual).append((v, f))
    return visual, collision


def _whole_mesh(model, spec, g: int, folder: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Geom ``g``'s mesh file read by trimesh, in the geom's frame; None where it is not a mesh
    geom or its file is not one trimesh reads (a MuJoCo ``.msh``: MuJoCo's own copy is whole)."""
    import mujoco
    from scipy.spatial.transform import Rotation

    if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
        return None
    m = int(model.geom_dataid[g])
    file = spec.meshes[m].file
    meshdir = Path(spec.compiler.meshdir or "")
    where = (meshdir if meshdir.is_absolute() else folder / meshdir) / file
    if not file or where.suffix.lower() not in TRIMESH_SUFFIXES or not where.is_file():
        return None
    try:
        read = _read_trimesh(where)
    except BadMesh:
        return None
    w, x, y, z = model.mesh_quat[m]
    turn = Rotation.from_quat([x, y, z, w]).as_matrix()
    v = (read.vertices * model.mesh_scale[m] - model.mesh_pos[m]) @ turn
    return v, read.faces


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``1 part``, ``2 parts``: a count and its noun."""
    return f"{n} {noun if n == 1 else many or noun + 's'}"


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
