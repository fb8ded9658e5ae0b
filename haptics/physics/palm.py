"""The physical palm-only hand (Yan et al. 2018): the hand of ``assets/mjcf/hand.xml`` without its
finger, and its one reflex, rolling over an edge it feels.

Its six actions are the palm/finger hand's translations and rotations. A translation slides the
pad half a cell and pauses; the palm's skin (the ``palm_contact`` sensor: its strongest contacts'
forces and points) then says whether the pad's leading half still lies on something. Where it
does, the pad slides on for the second half, as on a face. Where no contact reaches further
ahead than ``MotionConfig.edge_reach`` of the pad's half edge, the leading half hangs over an
edge: the hand rolls a quarter turn about the line under the pad's centre, down onto the face
beyond, and slides the second half of the cell along it. The reflex reads the skin and the
hand's own commands only (the roll's line is where the pad's centre was commanded); the object
is never consulted. On a box every translation is then allowed, as the palm-only rules say
(docs/model.md section 3), and a wall ahead (a polycube's concave edge) still stops the palm:
blocked, as on the palm/finger hand.
"""

from __future__ import annotations

import mujoco
import numpy as np

from haptics.physics.hands import PhysicalHands
from haptics.physics.motion import DIRECTIONS, Pose, Trajectory, compose, palm_motions, quat_matrices
from haptics.physics.scene import HAND_PREFIX
from haptics.physics.slip import SlipFeatures, classify_palm


class PalmHands(PhysicalHands):
    """A batch of physical palm-only hands (see the module); the same interface as
    ``PhysicalHands``, with the six actions of ``haptics.rules.actions.UNARTICULATED`` and one
    touch bit (the palm's)."""

    FINGER = False

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        motions = self._motions
        self._rolled_ctrl = {a: self._servo_ctrl(t) for a, t in motions.rolled.items()}
        self._rolled_targets = {a: self._servo_targets(t) for a, t in motions.rolled.items()}
        self._pad_reach = float(self.pad_half_sizes[0, 0])  # the pad's half edge
        self.rolled = np.zeros(0, bool)
        """Per hand of the last ``act``'s rows, whether it rolled over an edge."""

    def _trajectories(self, m: mujoco.MjModel) -> list[Trajectory]:
        pad_half = float(m.geom(HAND_PREFIX + "palm").size[2])
        self._motions = palm_motions(self.config.motion, self.config.scene.timestep, self.cell, pad_half)
        return self._motions.straight

    def _plan(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Pose]]:
        self.rolled = np.zeros(len(rows), bool)
        return super()._plan(rows, actions)

    def _cuts(self, i: int, action: int) -> tuple[int, ...]:
        if action in DIRECTIONS:  # a translation feels for an edge half way
            return (self._n_early, self._motions.feel_step)
        return (self._n_early,)

    def _classify(self, features: SlipFeatures) -> int:
        return classify_palm(features, self.config.slip)

    def edge_ahead(self, sensed: np.ndarray, anchor: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Whether the skin feels an edge under the pad ``[k]``: over sensor rows ``sensed``
        ``[k, t, nsensordata]``, no contact with a force lies further along the pad's direction of
        travel ``directions`` ``[k, 3]`` (anchor frame) than ``edge_reach`` of its half edge ahead
        of the pad's commanded centre, half a cell along it; ``anchor`` ``[k, 7]`` is the anchor's
        pose (position, quaternion). Where nothing touches at all, no edge is felt."""
        slots = self.skin(sensed)
        pressed = slots[:, :, 1] > 0.0
        rel = np.einsum("kcj,kji->kci", slots[:, :, 4:7] - anchor[:, None, 0:3], quat_matrices(anchor[:, 3:7]))
        ahead = np.einsum("kci,ki->kc", rel, directions) - self.cell / 2
        reach = np.where(pressed, ahead, -np.inf).max(axis=1)
        return pressed.any(axis=1) & (reach < self.config.motion.edge_reach * self._pad_reach)

    def _steer(
        self, live: np.ndarray, rows: np.ndarray, acts: np.ndarray, step: int, sensed: np.ndarray, state: np.ndarray
    ) -> None:
        if step != self._motions.feel_step:
            return
        moving = np.isin(acts[live], list(DIRECTIONS))
        if not moving.any():
            return
        idx = live[moving]
        n_feel = round(self.config.motion.feel_time / self.config.scene.timestep)
        nu = self._nu
        directions = np.array([DIRECTIONS[int(a)] for a in acts[idx]], dtype=np.float64)
        edge = self.edge_ahead(sensed[moving, -n_feel:], self._ctrl_now[idx, step - 1, nu : nu + 7], directions)
        for i in idx[edge].tolist():
            a = int(acts[i])
            self._ctrl_now[i, step:, :nu] = self._rolled_ctrl[a][step:]
            self._targets_now[i, step:] = self._rolled_targets[a][step:]
            self._ends_now[i] = compose(self.poses[int(rows[i])], self._motions.rolled[a])
            self.rolled[i] = True
