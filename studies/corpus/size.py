"""An object's size as its own package gives it, worked out without the importer (``package_size``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from studies.corpus.catalogue import BadReference, Reference


def package_size(path: Path, reference: Reference) -> np.ndarray:
    """The object's size (x, y, z, metres) as its own package gives it, worked out without the
    importer: for a model (``mjcf``, ``urdf``), MuJoCo compiles it as the package ships it
    and its geoms' axis-aligned extent in the world frame is taken (mesh geoms from their
    vertices, placed by the geom's pose; primitives from their sizes); for a mesh file
    (``scale``), the extent of the vertices its faces use (trimesh) times the scale the
    package's model gives it. ``BadReference`` when there is none, or it cannot be had."""
    if reference.how in ("mjcf", "urdf"):
        return _model_extent(path, reference.how)
    if reference.how == "scale":
        import trimesh

        try:
            mesh = trimesh.load(str(path), force="mesh", process=False)
            used = np.asarray(mesh.vertices)[np.unique(np.asarray(mesh.faces))]
        except Exception as e:  # trimesh raises many kinds of errors for files it cannot parse
            raise BadReference(f"{path.name}: trimesh cannot read it ({type(e).__name__}: {e})") from e
        if len(used) == 0:
            raise BadReference(f"{path.name}: no faces")
        return (used.max(axis=0) - used.min(axis=0)) * np.asarray(reference.scale)
    raise BadReference("no model of the package uses this mesh")


def _model_extent(path: Path, how: str) -> np.ndarray:
    """The axis-aligned extent, in the world frame, of every solid geom of the model at
    ``path`` as MuJoCo compiles it (planes and height fields left out). Materials and textures
    are dropped first (the wheel's textures are not extracted); a URDF's inertias too (they are
    not its geometry, and random_urdfs' give izz = 0, which MuJoCo refuses)."""
    import mujoco

    geom_types = mujoco.mjtGeom
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        for element in (*spec.geoms, *spec.sites):
            element.material = ""
        for asset in (*spec.materials, *spec.textures):
            spec.delete(asset)
        if how == "urdf":
            spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
            for body in spec.bodies:
                body.fullinertia[:] = np.nan
        model = spec.compile()
    except Exception as e:  # MuJoCo reports every problem of a model as one exception
        raise BadReference(f"{path.name}: MuJoCo cannot compile it ({str(e).strip().splitlines()[0]})") from e
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for g in range(model.ngeom):
        rot, pos, size, kind = (
            data.geom_xmat[g].reshape(3, 3),
            data.geom_xpos[g],
            model.geom_size[g],
            model.geom_type[g],
        )
        if kind == geom_types.mjGEOM_MESH:
            m = model.geom_dataid[g]
            vertices = model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]]
            world = vertices.astype(np.float64) @ rot.T + pos
            low, high = np.minimum(low, world.min(axis=0)), np.maximum(high, world.max(axis=0))
            continue
        half = _primitive_half_extent(kind, size, rot)
        if half is not None:
            low, high = np.minimum(low, pos - half), np.maximum(high, pos + half)
    if not np.isfinite(low).all():
        raise BadReference(f"{path.name}: the model has no solid geoms")
    return high - low


def _primitive_half_extent(kind, size: np.ndarray, rot: np.ndarray) -> np.ndarray | None:
    """Half the world-frame extent of a primitive geom of MuJoCo's ``size`` turned by ``rot``
    (exact), or None for a geom that is not a solid (a plane, a height field)."""
    import mujoco

    t = mujoco.mjtGeom
    axis = np.abs(rot[:, 2])  # where the geom's own z (a capsule's or a cylinder's axis) points
    if kind == t.mjGEOM_BOX:
        return np.abs(rot) @ size
    if kind == t.mjGEOM_SPHERE:
        return np.full(3, size[0])
    if kind == t.mjGEOM_CAPSULE:
        return axis * size[1] + size[0]
    if kind == t.mjGEOM_CYLINDER:  # the rim's disc of radius r spans r * sqrt(1 - a_i^2) along axis i
        return axis * size[1] + size[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
    if kind == t.mjGEOM_ELLIPSOID:
        return np.sqrt((rot * size) ** 2 @ np.ones(3))
    return None
