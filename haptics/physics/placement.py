"""Where the object stands in the world: a rigid placement, and how hand poses and contact points
are carried between the object's frame and the world's."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from haptics.physics.motion import Pose


@dataclasses.dataclass(frozen=True)
class Placement:
    """Where the object stands in the world: ``world = rot @ object + pos`` (metres).

    Everything the hand feels is measured relative to the hand or the object (pad velocities
    in the pads' frames, touch, the hinge), so a placement changes no outcome: the
    representation is object-centred. Only world-frame readings (``Outcome.palm_position``)
    change with it.
    """

    pos: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    rot: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))

    @staticmethod
    def random(rng: np.random.Generator, reach: float = 0.25) -> Placement:
        """A uniformly random rotation and a translation uniform in ``[-reach, reach]^3`` metres."""
        return Placement(rng.uniform(-reach, reach, size=3), Rotation.random(random_state=rng).as_matrix())

    @staticmethod
    def parse(text: str) -> Placement:
        """``X,Y,Z,RX,RY,RZ``: metres, then extrinsic x-y-z rotations in degrees."""
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            values = []
        if len(values) != 6 or not np.isfinite(values).all():
            raise ValueError(f"a pose is X,Y,Z,RX,RY,RZ (metres, degrees), got {text!r}")
        return Placement(np.array(values[:3]), Rotation.from_euler("xyz", values[3:], degrees=True).as_matrix())

    def quat(self) -> np.ndarray:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(self.rot, dtype=np.float64).ravel())
        return q

    def to_world(self, pose: Pose) -> Pose:
        return Pose(pos=self.rot @ pose.pos + self.pos, rot=self.rot @ pose.rot, hinge=pose.hinge)

    def to_object(self, points: np.ndarray) -> np.ndarray:
        """World points ``[..., 3]`` in the object's frame."""
        return (np.asarray(points) - self.pos) @ self.rot
