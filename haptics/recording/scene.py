"""What the recording's 3D views draw of the world: the object as MuJoCo collides it, its
location squares (or patches) outlined in their face's colour with the faces named, the
landmarks, the pads, and the camera of the close view that follows the palm."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr

from haptics.objects.box import FACES
from haptics.objects.patches import PatchedMesh
from haptics.recording.layout import Scene

FACE_COLOURS = {
    "+x": (230, 75, 60),
    "-x": (120, 35, 30),
    "+y": (80, 180, 80),
    "-y": (30, 90, 40),
    "+z": (70, 130, 230),
    "-z": (30, 50, 120),
}
"""Colour of each face in the unit-location map (light: + faces, dark: - faces)."""
PADS = ("palm", "finger")
"""The hand's pads, as the recording names them (the palm-only hand: the palm alone)."""
LANDMARK = (250, 170, 30)
CONTACT = (255, 40, 40)
TRUE_LOCATION = (255, 255, 255)
EYE_DISTANCE = 0.2
"""How far (m) the close view's camera stands off the palm, outwards and a little aside."""
NORMALS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
"""The outward normal of each of ``FACES``."""


@dataclass
class Drawn:
    """What the recorder needs later of the drawn world: where each location is, its outline
    (lifted over the surface) and face, the hit map's row names, and the palm's thin axis."""

    scene: Scene
    centres: np.ndarray
    outlines: list[list[np.ndarray]]
    face_of: list[str]
    row_names: tuple[list[int], list[str]]
    palm_axis: int = 2


def object_scene(hands, obj, motions: bool) -> tuple[Scene, np.ndarray, np.ndarray]:
    """The object's ``Scene`` (centre, largest extent, locations) and its mesh as MuJoCo has it."""
    vertices, faces = hands.object_mesh(0)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre = tuple(float(c) for c in (lo + hi) / 2)
    return Scene(centre, float((hi - lo).max()), int(obj.n_locations), motions), vertices, faces


def draw_world(rec, hands, obj, landmarks, scene: Scene, vertices, faces, hand: bool) -> Drawn:
    """Log the static world: the object, its outlines, landmarks, faces' names and (``hand``)
    the pads and the close view's camera."""
    cell = hands.cell
    rec.log(
        "world/object",
        rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces, albedo_factor=(0.72, 0.72, 0.76, 1.0)),
        static=True,
    )
    drawn = (
        _patches(rec, hands, obj, landmarks, cell)
        if isinstance(obj, PatchedMesh)
        else _squares(rec, hands, obj, landmarks, cell)
    )
    drawn.scene = scene
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    rec.log(  # the faces named where the outlines' colours are: a legend on the object
        "world/object/faces",
        rr.Points3D(
            np.asarray(scene.centre) + NORMALS * ((hi - lo) / 2 + 0.012),
            radii=0.003,
            colors=[FACE_COLOURS[f] for f in FACES],
            labels=[f"face {f}" for f in FACES],
            show_labels=True,
        ),
        static=True,
    )
    if not hand:  # no hand is recorded (reach): none is drawn
        return drawn
    halves = hands.pad_half_sizes  # palm and finger, or the palm alone
    drawn.palm_axis = int(np.argmin(halves[0]))
    for part, half, colour in zip(PADS, halves, ((60, 60, 70, 150), (110, 110, 125, 150)), strict=False):
        rec.log(  # half transparent: the contacts and the true square under them show
            f"world/hand/{part}",
            rr.Boxes3D(half_sizes=[half], colors=[colour], fill_mode="solid"),
            static=True,
        )
    rec.log("world/eye", rr.Pinhole(fov_y=0.9, aspect_ratio=1.6, image_plane_distance=0.02), static=True)
    return drawn


def _squares(rec, hands, obj, landmarks, cell: float) -> Drawn:
    place = hands.placement

    def outline(loc, scale: float = 1.0, lift: float = 0.0) -> np.ndarray:
        centre = np.array(loc.centre, dtype=np.float64) * cell / 2
        local = centre + (square_outline(loc, cell) - centre) * scale + NORMALS[FACES.index(loc.face)] * lift
        return local @ place.rot.T + place.pos

    rec.log(
        "world/object/squares",
        rr.LineStrips3D(
            [outline(loc) for loc in obj.locations],
            colors=[FACE_COLOURS[loc.face] for loc in obj.locations],
            radii=0.0006,
        ),
        static=True,
    )
    if len(landmarks):  # outlines inside the squares: they mark, and do not hide, the object
        marks = [outline(obj.locations[int(j)], 0.7, 0.001) for j in landmarks]
        rec.log("world/object/landmarks", rr.LineStrips3D(marks, colors=LANDMARK, radii=0.001), static=True)
    centres = np.array([loc.centre for loc in obj.locations], dtype=np.float64) * cell / 2
    starts = [k for k, loc in enumerate(obj.locations) if k == 0 or loc.face != obj.locations[k - 1].face]
    return Drawn(
        scene=None,
        centres=centres @ place.rot.T + place.pos,
        outlines=[[outline(loc, 0.92, 0.002)] for loc in obj.locations],
        face_of=[loc.face for loc in obj.locations],
        row_names=(starts, [obj.locations[k].face for k in starts]),  # a name per face: readable
    )


def _patches(rec, hands, obj, landmarks, cell: float) -> Drawn:
    """A curved object's patch borders, coloured by the face each patch looks towards."""
    fine, place = obj.mesh, hands.placement
    pairs = fine.face_adjacency
    border = obj.face_patch[pairs[:, 0]] != obj.face_patch[pairs[:, 1]]
    edges = (fine.vertices * cell @ place.rot.T + place.pos)[fine.face_adjacency_edges[border]]
    colours = [FACE_COLOURS[obj.faces_of[p]] for p in obj.face_patch[pairs[border, 0]]]
    rec.log("world/object/squares", rr.LineStrips3D(edges, colors=colours, radii=0.0004), static=True)
    if len(landmarks):
        rec.log(
            "world/object/landmarks",
            rr.Points3D(
                (obj.centres[np.asarray(landmarks, dtype=int)] * cell) @ place.rot.T + place.pos,
                colors=LANDMARK,
                radii=0.005,
            ),
            static=True,
        )
    normals = obj.normals @ place.rot.T
    outlines: list[list[np.ndarray]] = [[] for _ in range(obj.n_locations)]
    for side in (0, 1):  # each border edge outlines the patches on both its sides
        for p, edge in zip(obj.face_patch[pairs[border, side]], edges, strict=True):
            outlines[p].append(edge + normals[p] * 0.002)
    rows = list(range(0, obj.n_locations, max(1, math.ceil(obj.n_locations / 8))))
    return Drawn(
        scene=None,
        centres=obj.centres * cell @ place.rot.T + place.pos,
        outlines=outlines,
        face_of=list(obj.faces_of),
        row_names=(rows, [f"patch {p}" for p in rows]),
    )


def eye_poses(palm: np.ndarray, palm_xyzw: np.ndarray, axis: int, centre) -> tuple[np.ndarray, np.ndarray]:
    """Poses ``[k, 3]``, ``[k, 4]`` (xyzw) of a camera (x right, y down, z forward) that looks at
    the palm from ``EYE_DISTANCE`` outside it: along the palm's thin axis, on the side away from
    the object's centre, and a little aside and above, so that the pads and what is under them
    show."""
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_quat(palm_xyzw).as_matrix()  # [k, 3, 3]
    normal = rot[:, :, axis]
    normal *= np.where(((palm - np.asarray(centre)) * normal).sum(axis=1) < 0, -1.0, 1.0)[:, None]
    up = np.where(np.abs(normal[:, 2:3]) > 0.9, np.array([[0.0, 1.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]))
    aside = np.cross(normal, up)
    aside /= np.linalg.norm(aside, axis=1, keepdims=True)
    above = np.cross(aside, normal)  # normal, aside, above: orthonormal
    eye = palm + EYE_DISTANCE * (0.8 * normal + 0.45 * aside + 0.3 * above)
    forward = palm - eye
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    down = np.cross(forward, right)
    camera = np.stack([right, down, forward], axis=2)  # columns: the camera's axes in the world
    return eye, Rotation.from_matrix(camera).as_quat()


def xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) quaternions as rerun's (x, y, z, w)."""
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def square_outline(loc, cell: float) -> np.ndarray:
    """The four corners (and the first again) of a location square, in metres."""
    centre = np.array(loc.centre, dtype=np.float64) * cell / 2
    axis = FACES.index(loc.face) // 2
    t1, t2 = [np.eye(3)[i] * cell / 2 for i in range(3) if i != axis]
    corners = [centre - t1 - t2, centre + t1 - t2, centre + t1 + t2, centre - t1 + t2]
    return np.array([*corners, corners[0]])
