"""The MuJoCo scene: the hand of ``assets/mjcf/hand.xml`` attached beside an object mesh.

Built with ``mujoco.MjSpec``: the object is drawn as a mesh made by trimesh and collides as
its mesh (a box), one box per cell (a polycube) or its convex parts, those that are spheres or
capsules as MuJoCo's primitives (``haptics.objects.primitives``); each tactile
landmark is a thin patch geom of its own, flush with its square. The object's frame is the
world frame.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from haptics.objects.box import Box, face_normal
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube

ASSETS = Path(__file__).resolve().parents[2] / "assets" / "mjcf"
HAND_XML = ASSETS / "hand.xml"
"""The hand model (palm, finger, hinge, touch sites, servos, sensors)."""

HAND_PREFIX = "hand/"
"""Prefix of every name the hand brings into a scene."""
CONTACT_DATA = 10
"""Numbers per contact of the palm's skin (the ``palm_contact`` sensor): found, force (3, the
normal first, in the contact frame), point (3) and normal (3), in the world frame."""


@dataclasses.dataclass(frozen=True)
class Compliance:
    """The palm servo of a hand on a curved object, soft where it meets the surface: along the
    pad's normal a weak spring pressed far below the surface (a near-constant force, the
    preload, whatever the surface does under the pad) and in tilt a weak spring the contact
    turns (the pad lies down on the surface it presses). Heading, sliding and turning about the
    normal stay stiff. The dampings are critical for the hand's mass (70 g) and the palm's inertia."""

    normal_stiffness: float = 20.0
    """N/m; the preload falls by 0.02 N per millimetre the surface drops away."""
    normal_damping: float = 2.4
    """N s/m."""
    tilt_stiffness: float = 0.005
    """N m/rad (the boxes' stiff servo: 4)."""
    tilt_damping: float = 6e-4
    """N m s/rad."""
    preload: float = 0.5
    """N: the force pressing the palm on the surface (the boxes' stiff servo presses about as hard)."""

    @property
    def press(self) -> float:
        """How far below the surface the normal servo's target lies, in metres."""
        return self.preload / self.normal_stiffness


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """Simulation settings and the object's size; see assets/mjcf/README.md for each number."""

    cell: float = 0.05
    """Edge of one unit cell, in metres (the hand's pads are 4.5 cm, one cell 5 cm)."""
    timestep: float = 0.002
    """Physics step, in seconds (0.004 and larger broke agreement in the feasibility study)."""
    iterations: int = 30
    """Newton solver iterations per step."""
    landmark_size: float = 0.047
    """Edge of a landmark patch, in metres (a square is one cell; a small rim stays bare)."""
    landmark_thickness: float = 0.001
    """Thickness of a landmark patch, in metres."""
    landmark_recess: float = 0.0002
    """Depth of a patch's top face below the surface, in metres: the patch carries no load."""
    landmark_gap: float = 0.0006
    """Distance, in metres, within which a pad's contact with a patch is reported. The patch's
    ``margin`` is 0 and this is its ``gap``: contacts in [margin, margin + gap) are detected but
    excluded from the solver, so a patch is sensed and never pushes."""
    primitives: bool = True
    """A curved mesh's convex parts that are spheres or capsules collide as those primitives
    (``haptics.objects.primitives``; those that are boxes too, with ``box_geoms``); False: every
    part as its mesh."""
    box_geoms: bool = False
    """A box or a polycube collides as the fewest box geoms that partition its cells
    (``Polycube.boxes``); False (the default): a box as its mesh, a polycube as one box per cell.
    The fewest boxes step 0 to 20 % faster, but the palm's touch bit dropped after a slide in 3 of
    170 000 walk actions (L, 4x3x2) where the mesh and the cell boxes never lose it
    (docs/decisions.md, "Cheaper physics steps")."""
    compliance: Compliance = dataclasses.field(default_factory=Compliance)
    """The palm servo of translations on curved objects (``compliant``); every other motion, and
    every motion on a box, has the stiff servo of ``assets/mjcf/hand.xml``."""


class BadScene(ValueError):
    """A scene that cannot be built (bad landmark ids, a degenerate mesh...)."""


def box_mesh(obj: Box, cell: float) -> trimesh.Trimesh:
    """A watertight mesh of the object's surface: a box spanning ``[0, X] x [0, Y] x [0, Z]``
    cells, or a polycube's exposed cell faces (two triangles each, vertices merged)."""
    if isinstance(obj, Polycube):
        return polycube_mesh(obj, cell)
    extents = np.array(obj.size, dtype=np.float64) * cell
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation(extents / 2)
    return mesh


def polycube_mesh(cube: Polycube, cell: float) -> trimesh.Trimesh:
    vertices, faces = [], []
    for loc in cube.locations:
        n = np.array(face_normal(loc.face), dtype=np.float64)
        axis = int(np.flatnonzero(n)[0])
        t1, t2 = (np.eye(3)[i] for i in range(3) if i != axis)
        if np.dot(np.cross(t1, t2), n) < 0:
            t1, t2 = t2, t1  # counter-clockwise seen from outside
        c = np.array(loc.centre, dtype=np.float64) / 2
        k = len(vertices)
        vertices += [c - (t1 + t2) / 2, c + (t1 - t2) / 2, c + (t1 + t2) / 2, c + (t2 - t1) / 2]
        faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
    mesh = trimesh.Trimesh(np.array(vertices) * cell, np.array(faces), process=True)
    mesh.merge_vertices()
    return mesh


FINGER_PARTS = {"sensor": ("finger_touch", "finger_vel", "finger_gyro", "bend"), "actuator": ("bend",)}
"""What the hand's finger brings besides its body (and the hinge, joint and geom in it)."""
PALM_SKIN_CONTACTS = 8
"""Contacts the palm-only hand's skin reports (``palm_contact``; the palm/finger hand's: 4). Its
reflex asks how far ahead the contacts reach: a pad straddling the seam between two cells'
collision boxes of a polycube touches each with up to 4, and the 4 strongest could all lie on
the box behind (a false edge, measured: a roll into the T's stem in 5 of 10 000 walk actions)."""


def hand_spec(finger: bool = True) -> mujoco.MjSpec:
    """The hand of ``assets/mjcf/hand.xml``; without ``finger``, the palm alone (the palm-only hand
    of Yan et al. 2018: the same palm, servos and palm sensors, the finger's body, hinge, servo and
    sensors deleted)."""
    spec = mujoco.MjSpec.from_file(str(HAND_XML))
    if not finger:
        for name in FINGER_PARTS["sensor"]:
            spec.delete(spec.sensor(name))
        for name in FINGER_PARTS["actuator"]:
            spec.delete(spec.actuator(name))
        spec.delete(spec.body("finger"))
        spec.sensor("palm_contact").intprm[2] = PALM_SKIN_CONTACTS  # intprm: data, reduce, num
    return spec


def build_spec(obj: Box, landmarks: Sequence[int], config: SceneConfig, finger: bool = True) -> mujoco.MjSpec:
    """The scene as an ``MjSpec``: hand (with or without its ``finger``), object mesh, landmark patches."""
    landmarks = [int(x) for x in landmarks]
    if len(set(landmarks)) != len(landmarks) or any(not 0 <= x < obj.n_locations for x in landmarks):
        raise BadScene(f"landmarks must be distinct location ids in 0..{obj.n_locations - 1}, got {landmarks}")
    spec = mujoco.MjSpec()
    spec.modelname = f"hand_on_{obj.name}"
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.iterations = config.iterations
    spec.option.gravity = [0.0, 0.0, 0.0]  # the object is held; the hand presses itself onto it
    spec.attach(hand_spec(finger), prefix=HAND_PREFIX, frame=spec.worldbody.add_frame())
    if isinstance(obj, PatchedMesh):
        _curved_object(spec, obj, landmarks, config)
        return spec

    mesh = box_mesh(obj, config.cell)
    spec.add_mesh(name="object", uservert=mesh.vertices.ravel().tolist(), userface=mesh.faces.ravel().tolist())
    # The object is drawn as its mesh. A box collides as that mesh (its hull is exact), a polycube
    # as one box per cell (MuJoCo collides a mesh as its convex hull, which would fill a notch);
    # with ``box_geoms`` either as the fewest boxes that partition its cells.
    concave = isinstance(obj, Polycube)
    body = _object_body(spec, collides=not (config.box_geoms or concave))
    if config.box_geoms:
        boxes = obj.boxes()
    elif concave:
        boxes = [(c, tuple(int(x) + 1 for x in c)) for c in sorted(obj.cells)]
    else:
        boxes = []
    for i, (low, high) in enumerate(boxes):
        low, high = np.array(low, dtype=np.float64) * config.cell, np.array(high, dtype=np.float64) * config.cell
        body.add_geom(
            name=f"object_part{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=((low + high) / 2).tolist(),
            size=((high - low) / 2).tolist(),
            rgba=[0.55, 0.6, 0.7, 0.0],
            friction=[0.5, 0.005, 0.0001],
            group=3,
        )
    half = config.landmark_size / 2
    for j, loc_id in enumerate(landmarks):
        loc = obj.locations[loc_id]
        n = np.array(face_normal(loc.face), dtype=np.float64)
        depth = config.landmark_recess + config.landmark_thickness / 2
        centre = np.array(loc.centre, dtype=np.float64) * config.cell / 2 - n * depth
        size = np.where(n != 0, config.landmark_thickness / 2, half)
        body.add_geom(
            name=f"landmark{j}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=centre.tolist(),
            size=size.tolist(),
            rgba=[0.9, 0.3, 0.2, 1.0],
            margin=0.0,
            gap=config.landmark_gap,
            group=0,
        )
    return spec


def _object_body(spec: mujoco.MjSpec, collides: bool) -> mujoco.MjsBody:
    """The object's body and its drawn mesh geom ``object`` (colliding, or drawn only)."""
    body = spec.worldbody.add_body(name="object")
    body.add_geom(
        name="object",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="object",
        rgba=[0.55, 0.6, 0.7, 1.0],
        friction=[0.5, 0.005, 0.0001],
        group=0,
        contype=int(collides),
        conaffinity=int(collides),
    )
    return body


def _curved_object(spec: mujoco.MjSpec, obj: PatchedMesh, landmarks: Sequence[int], config: SceneConfig) -> None:
    """A curved object: drawn as its mesh, collided as its convex parts, landmarks as patch hulls."""
    cell = config.cell
    parts = obj.collision_parts()
    spec.add_mesh(
        name="object", uservert=(obj.raw.vertices * cell).ravel().tolist(), userface=obj.raw.faces.ravel().tolist()
    )
    # Each part that is a sphere or a capsule within PRIMITIVE_TOLERANCE collides as that
    # primitive (a box too, with ``box_geoms``); the rest as mesh geoms (a convex object that is
    # no primitive: the drawn mesh).
    shapes = obj.collision_primitives() if config.primitives else [None] * len(parts.parts)
    shapes = [None if p is not None and p.kind == "box" and not config.box_geoms else p for p in shapes]
    body = _object_body(spec, collides=parts.convex and shapes[0] is None)
    for i, ((v, f), shape) in enumerate(zip(parts.parts, shapes, strict=True)):
        if parts.convex and shape is None:
            break
        look = {"rgba": [0.55, 0.6, 0.7, 0.0], "friction": [0.5, 0.005, 0.0001], "group": 3}
        if shape is not None:
            shape = shape.scaled(cell)
            kind = {"box": mujoco.mjtGeom.mjGEOM_BOX, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE}.get(
                shape.kind, mujoco.mjtGeom.mjGEOM_CAPSULE
            )
            size = np.zeros(3)
            size[: len(shape.size)] = shape.size
            body.add_geom(
                name=f"object_part{i}",
                type=kind,
                pos=shape.pos.tolist(),
                quat=shape.quat.tolist(),
                size=size.tolist(),
                **look,
            )
            continue
        spec.add_mesh(name=f"object_part{i}", uservert=(v * cell).ravel().tolist(), userface=f.ravel().tolist())
        body.add_geom(name=f"object_part{i}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"object_part{i}", **look)
    fine = obj.mesh
    for j, patch in enumerate(landmarks):
        faces = fine.faces[obj.face_patch == patch]
        top = fine.vertices[np.unique(faces)] * cell
        n = obj.normals[patch]
        # The hull of a patch bridges a dish: sink it by the dish's depth and sense that much further.
        centre = obj.centres[patch] * cell
        sink = max(0.0, float(((top - centre) @ n).max()))
        depth = config.landmark_recess + sink
        hull = np.concatenate([top - n * depth, top - n * (depth + config.landmark_thickness)])
        spec.add_mesh(name=f"landmark{j}", uservert=hull.ravel().tolist())
        body.add_geom(
            name=f"landmark{j}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"landmark{j}",
            rgba=[0.9, 0.3, 0.2, 1.0],
            margin=0.0,
            gap=config.landmark_gap + sink,
            group=0,
        )


def compliant(model: mujoco.MjModel, soft: Compliance, tilt: bool = True) -> mujoco.MjModel:
    """A copy of a scene whose palm servo is soft along the pad's normal and (``tilt``) in tilt."""
    out = copy.copy(model)
    normal, turn = (soft.normal_stiffness, soft.normal_damping), (soft.tilt_stiffness, soft.tilt_damping)
    gains = {"z": normal, "rx": turn, "ry": turn} if tilt else {"z": normal}
    for axis, (k, c) in gains.items():
        i = out.actuator(HAND_PREFIX + axis).id  # a position servo: force = k (target - q) - c q'
        out.actuator_gainprm[i, 0], out.actuator_biasprm[i, 1], out.actuator_biasprm[i, 2] = k, -k, -c
    return out


def build_model(obj: Box, landmarks: Sequence[int], config: SceneConfig, finger: bool = True) -> mujoco.MjModel:
    try:
        return build_spec(obj, landmarks, config, finger).compile()
    except ValueError as e:
        if isinstance(e, BadScene):
            raise
        raise BadScene(f"MuJoCo could not compile the scene for the {obj.name} box: {e}") from e
