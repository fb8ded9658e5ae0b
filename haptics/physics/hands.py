"""Physical hands: a batch of palm/finger hands in MuJoCo, each on its own copy of the object.

An action is an open-loop servo trajectory (``haptics.physics.motion``) run in C by
``mujoco.rollout``, all hands of the batch at once. Whether it was possible is read from the
sensors alone: the pose servos' tracking error (blocked) and the touch sensors after the hold
(contact lost). A refused action is undone by restoring the physics state saved before it.
What the hand feels (slip event, bent bit, contacts, landmarks) comes from sensors and
contacts; the ground-truth square comes from the contact points and goes to observers only.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence

import mujoco
import mujoco.rollout
import numpy as np

from haptics.objects.box import Box, face_normal
from haptics.objects.polycube import Polycube
from haptics.physics.motion import (
    MotionConfig,
    Pose,
    Trajectory,
    compose,
    measured_state,
    nominal_pose,
    trajectories,
)
from haptics.physics.noise import SensorNoise
from haptics.physics.placement import Placement
from haptics.physics.scene import CONTACT_DATA, HAND_PREFIX, SceneConfig, build_model
from haptics.physics.slip import NONE, SlipConfig, SlipFeatures, classify, integrate
from haptics.rules.hands import HandState

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
WATCHED_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_CONTACTFULL,
    mujoco.mjtWarning.mjWARN_CNSTRFULL,
)
"""MuJoCo warnings that mean the physics can no longer be trusted."""

CONTACT_TOLERANCE = 0.003
"""Distance, in metres, within which a contact point counts as lying on a face."""


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """The physical world's settings."""

    scene: SceneConfig = dataclasses.field(default_factory=SceneConfig)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    slip: SlipConfig = dataclasses.field(default_factory=SlipConfig)
    noise: SensorNoise = dataclasses.field(default_factory=SensorNoise)
    """Noise on what the hand senses (none by default)."""
    early_check: float = 0.06
    """Time into a move, in seconds, at which blocked hands stop (the rest run on)."""

    def uncut(self) -> PhysicsConfig:
        """These settings without the cheaper steps (for benchmarks and the check that the hand
        feels the same): the object collides as its meshes (a polycube as one box per cell, a
        curved object's parts as meshes, primitive or not) and every hold lasts its full
        ``hold_time``."""
        return dataclasses.replace(
            self,
            scene=dataclasses.replace(self.scene, primitives=False, box_geoms=False),
            motion=dataclasses.replace(self.motion, hold_min=self.motion.hold_time),
        )


def cores() -> int:
    """The cores this process may run on (its CPU affinity, not the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class HandTooLarge(ValueError):
    """The object's cells are smaller than the hand's pads: the hand cannot work on it."""


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What one hand's action did, as the sensors report it (plus ground truth, apart)."""

    allowed: bool
    reason: str
    """``moved``, ``blocked`` (tracking error), ``lost_contact`` or ``fault`` (physics blow-up)."""
    slip: int
    """The slip event: an action index, or ``slip.NONE``."""
    bent: int | None
    """1 when the hinge sensor reads more than 45 degrees (None: a hand without a finger)."""
    contacts: tuple[int, ...]
    """Touch bits (palm, finger), or (palm,) for the palm-only hand, after the hold."""
    landmarks: tuple[int, ...]
    """Indices of the landmark bits touched by either pad."""
    location: int | None
    """Ground truth: the square under the palm's contact, else the finger's (observers only)."""
    measured: HandState
    """Ground truth: the discrete state nearest the measured palm pose (for checking only)."""
    palm_position: np.ndarray | None = None
    """The palm's centre in the world frame, metres (not object-centred: for the control feed)."""


@dataclasses.dataclass
class PhysicsStats:
    """Counters of a physical world's run."""

    actions: int = 0
    allowed: int = 0
    blocked: int = 0
    lost_contact: int = 0
    faults: int = 0
    physics_steps: int = 0
    placements: int = 0
    """Hands put down on the object (every reset of a hand, every try of a placement)."""
    placements_refused: int = 0
    """Of those, placements given up: where the palm did not rest (a curved world tries another
    patch), and dead ends (hands put elsewhere after every action there had been refused)."""


@dataclasses.dataclass(frozen=True)
class Frame:
    """One motion of the traced hand (``PhysicalHands.traced``), kept for observers."""

    action: int
    reason: str
    """``moved``, ``blocked``, ``lost_contact`` or ``fault``."""
    slip: int
    """The slip event it was felt as (``NONE`` when refused)."""
    features: SlipFeatures | None
    """What the slip discretiser integrated (None when refused)."""
    states: np.ndarray
    """``[k, nstate]`` states along the motion, every ``frame_every`` physics steps, the last included."""
    final: np.ndarray
    """The state the hand is in afterwards (the start again when refused)."""
    duration: float
    """Simulated seconds of the motion."""


def _slices(model: mujoco.MjModel) -> dict[str, slice]:
    out = {}
    for i in range(model.nsensor):
        name = model.sensor(i).name.removeprefix(HAND_PREFIX)
        out[name] = slice(model.sensor_adr[i], model.sensor_adr[i] + model.sensor_dim[i])
    return out


class PhysicalHands:
    """A batch of palm/finger hands; hand ``b`` explores a copy of ``obj`` with landmark squares
    ``landmarks[b]`` (``haptics.physics.palm.PalmHands``: the palm alone).

    ``threads`` (default: every core the process is given) step the batch's hands in parallel.
    Each motion starts from its hand's own state with a cold solver (no warm start left over
    from another hand's motion), so a hand's outcomes depend on nothing but its own history, and
    are the same to the bit for any number of threads and any batch it is in."""

    FINGER = True
    """Whether the hand has its finger (the scene's hand, its servos and its sensors)."""

    def __init__(
        self,
        obj: Box,
        landmarks: Sequence[Sequence[int]],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        threads: int | None = None,
    ):
        finger = self.FINGER
        self.obj = obj
        self.config = config = config or PhysicsConfig()
        cache: dict[tuple[int, ...], mujoco.MjModel] = {}
        self.landmarks = [tuple(int(x) for x in lm) for lm in landmarks]
        for lm in self.landmarks:
            if lm not in cache:
                cache[lm] = build_model(obj, lm, config.scene, finger=finger)
        self.models = [cache[lm] for lm in self.landmarks]
        m = self.models[0]
        self._data = {id(mm): mujoco.MjData(mm) for mm in cache.values()}
        self.threads = max(1, min(cores() if threads is None else int(threads), len(self.models)))
        """Threads stepping the batch (at most one per hand)."""
        self._rollout_data = [mujoco.MjData(m) for _ in range(self.threads)]
        self._pool = mujoco.rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)
        """The rollouts' thread pool (none started for one thread: it runs on the calling one)."""
        self._s = _slices(m)
        self._pose_index = np.array([self._s[f"pose_{k}"].start for k in ("x", "y", "z", "rx", "ry", "rz")])
        self._hinge_index = self._s["bend"].start if finger else None
        pads = ("palm", "finger") if finger else ("palm",)
        self._touch_index = np.array([self._s[f"{pad}_touch"].start for pad in pads])
        noise = config.noise
        self._noise_sd = noise.deviations(self._s, m.nsensordata) if noise.level > 0 else None
        self._noise = [np.random.default_rng([noise.seed, b]) for b in range(len(self.models))]
        self._skin = self._s["palm_contact"]
        self._skin_slots = (self._skin.stop - self._skin.start) // CONTACT_DATA
        self.cell = config.scene.cell
        self.pad_half = float(m.geom(HAND_PREFIX + "palm").size[2])
        pad_edge = 2 * float(m.geom(HAND_PREFIX + "palm").size[0])
        if pad_edge >= self.cell:
            raise HandTooLarge(
                f"the hand's pads are {pad_edge * 100:.1f} cm; cells of {self.cell * 100:.1f} cm are too small"
            )
        self._root = m.joint(HAND_PREFIX + "root").qposadr[0]
        self._bend = m.joint(HAND_PREFIX + "bend").qposadr[0] if finger else None
        self._palm_geom = m.geom(HAND_PREFIX + "palm").id
        self._object_geom = m.geom("object").id
        cell_geoms = [g for g in range(m.ngeom) if m.geom(g).name.startswith(("object_cell", "object_part"))]
        self._object_geoms = np.array(cell_geoms or [self._object_geom])  # what the hand collides with
        self._pads = np.array([m.geom(HAND_PREFIX + pad).id for pad in pads])
        self._landmark_geoms = [
            [mm.geom(f"landmark{j}").id for j in range(len(lm))]
            for mm, lm in zip(self.models, self.landmarks, strict=True)
        ]
        # Look-up tables by geom id (what a contact's geoms are), for reading contacts quickly.
        ngeom = max(mm.ngeom for mm in self.models)  # the scenes differ in their landmark patches only
        self._is_pad = np.zeros(ngeom, bool)
        self._is_pad[self._pads] = True
        self._is_object = np.zeros(ngeom, bool)
        self._is_object[self._object_geoms] = True
        self._landmark_of = []
        """Per hand, each geom's landmark index, or -1."""
        for ids in self._landmark_geoms:
            of = np.full(ngeom, -1, dtype=np.int64)
            of[np.asarray(ids, dtype=np.int64)] = np.arange(len(ids))
            self._landmark_of.append(of)
        self._palm_site = m.site(HAND_PREFIX + "palm").id
        kp = m.actuator_gainprm[:, 0].copy()
        kv = -m.actuator_biasprm[:, 2].copy()
        self._ff = kv / kp  # feed-forward: a target moving at v is commanded ahead by (kv / kp) v
        self._nu = m.nu
        """Servos: the palm's six, then the hinge's (a hand with a finger)."""
        self._traj = self._trajectories(m)
        self._ctrl = np.stack([self._servo_ctrl(t) for t in self._traj])  # [A, n, nu], hinge relative to the command
        self._targets = np.stack([self._servo_targets(t) for t in self._traj])
        self.n_steps = self._ctrl.shape[1]
        self._n_early = min(self.n_steps, max(1, round(config.early_check / config.scene.timestep)))
        self._n_read = max(1, round(config.motion.read_time / config.scene.timestep))
        hold = round(config.motion.hold_time / config.scene.timestep)  # every motion ends with its hold
        check = max(self._n_read, config.motion.settled_steps, round(config.motion.hold_min / config.scene.timestep))
        self._n_settle = self.n_steps - hold + check if check < hold else self.n_steps
        """The physics step at which hands whose servos have settled end their hold."""
        self.nstate = mujoco.mj_stateSize(m, STATE)
        self.state = np.zeros((len(self.models), self.nstate))
        self._good = np.zeros_like(self.state)
        self.poses: list[Pose | None] = [None] * len(self.models)
        self.contacts = np.zeros((len(self.models), len(pads)), dtype=np.int64)
        self.since_placed = np.zeros((len(self.models), 2), dtype=np.int64)
        """Per hand, actions tried and actions allowed since it was last placed."""
        self.touch_placed = np.zeros((len(self.models), len(pads)))
        """Per hand, the mean touch force (N) of its palm (and finger) over the last ``read_time`` of
        its settle when it was last placed (what its touch bits were read from)."""
        self.settled = np.zeros((len(self.models), 3))
        """Per hand, how far the palm settled from its commanded pose when it was last placed:
        position (cells), orientation (rad) and hinge (rad), as the servos' sensors read them."""
        self._last: list[Outcome | None] = [None] * len(self.models)
        self.stats = PhysicsStats()
        self.traced: int | None = None
        """A hand whose motions are kept in ``frames`` (for recordings); None keeps nothing."""
        self.frame_every = 20
        """Physics steps between the states a ``Frame`` keeps."""
        self.frames: list[Frame] = []
        """The traced hand's motions since an observer last emptied the list."""
        self.placed_readings = np.zeros((0, m.nsensordata))
        """The sensor readings over the last ``read_time`` of the latest placement's settle."""
        self.readings: tuple[np.ndarray, np.ndarray] | None = None
        """For observers: the hands of the last ``act`` and their sensor readings per physics step
        ``[k, n_steps, nsensordata]`` (NaN after a hand stopped: blocked, or settled early)."""
        self.ran = np.zeros(0, dtype=np.int64)
        """For observers: the physics steps each motion of the last ``act`` ran (its rows)."""
        self._scratch: dict[int, mujoco.MjData] = {}
        self.placement = Placement()
        """Where the object stands; the hands' poses are kept in the object's frame."""
        self._object_body = m.body("object").id
        if placement is not None:
            self.set_placement(placement)

    @property
    def batch_size(self) -> int:
        return len(self.models)

    @property
    def n_pads(self) -> int:
        """Pads that touch: palm and finger, or the palm alone."""
        return len(self._pads)

    def _trajectories(self, m: mujoco.MjModel) -> list[Trajectory]:
        """Each action's trajectory (the palm/finger hand's ten)."""
        hinge_point = m.body(HAND_PREFIX + "finger").pos.copy()
        return trajectories(self.config.motion, self.config.scene.timestep, self.cell, hinge_point)

    def _servo_ctrl(self, t: Trajectory) -> np.ndarray:
        """``[n, nu]`` controls of a trajectory: its servo targets with feed-forward (the hinge
        column relative to the commanded hinge)."""
        cols = [t.pos + self._ff[0:3] * t.vel, t.rotvec + self._ff[3:6] * t.angvel]
        if self.FINGER:
            cols.append((t.hinge + self._ff[6] * t.hinge_vel)[:, None])
        return np.concatenate(cols, axis=1)

    def _servo_targets(self, t: Trajectory) -> np.ndarray:
        """``[n, nu]`` servo targets of a trajectory (what tracking errors are measured against)."""
        cols = [t.pos, t.rotvec] + ([t.hinge[:, None]] if self.FINGER else [])
        return np.concatenate(cols, axis=1)

    def set_placement(self, placement: Placement) -> None:
        """Stand the object at ``placement`` (place the hands again afterwards)."""
        self.placement = placement
        for m in {id(mm): mm for mm in self.models}.values():
            m.body_pos[self._object_body] = placement.pos
            m.body_quat[self._object_body] = placement.quat()

    # -- checkpoints -------------------------------------------------------------------------

    def snapshot(self) -> dict[str, np.ndarray]:
        """Everything that changes as the hands act, as plain arrays (for checkpoints): the
        physics states, the commanded poses, the touch bits, the object's pose, the counters."""
        placed = np.array([p is not None for p in self.poses])
        poses = [p if p is not None else Pose(np.zeros(3), np.eye(3), 0.0) for p in self.poses]
        return {
            "state": self.state.copy(),
            "good": self._good.copy(),
            "contacts": self.contacts.copy(),
            "placed": placed,
            "pose_pos": np.stack([p.pos for p in poses]),
            "pose_rot": np.stack([p.rot for p in poses]),
            "pose_hinge": np.array([p.hinge for p in poses], dtype=np.float64),
            "pose_lift": np.array([p.lift for p in poses], dtype=np.float64),
            "since_placed": self.since_placed.copy(),
            "settled": self.settled.copy(),
            "placement_pos": np.asarray(self.placement.pos, dtype=np.float64),
            "placement_rot": np.asarray(self.placement.rot, dtype=np.float64),
            "stats": np.array(dataclasses.astuple(self.stats), dtype=np.int64),
        }

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        """Back to a ``snapshot`` of hands built for the same object and landmarks."""
        state = np.asarray(snapshot["state"], dtype=np.float64)
        if state.shape != self.state.shape:
            raise ValueError(f"a snapshot of other hands: physics state {state.shape}, expected {self.state.shape}")
        self.set_placement(Placement(np.array(snapshot["placement_pos"]), np.array(snapshot["placement_rot"])))
        self.state[...] = state
        self._good[...] = snapshot["good"]
        self.contacts[...] = snapshot["contacts"]
        lifts = snapshot.get("pose_lift", np.zeros(len(self.poses)))  # snapshots before lifts: boxes' 0
        pose_arrays = (snapshot["pose_pos"], snapshot["pose_rot"], snapshot["pose_hinge"], lifts)
        self.poses = [
            Pose(pos.copy(), rot.copy(), float(hinge), float(lift)) if placed else None
            for placed, pos, rot, hinge, lift in zip(snapshot["placed"], *pose_arrays, strict=True)
        ]
        self.since_placed[...] = snapshot.get("since_placed", np.zeros_like(self.since_placed))
        self.settled[...] = snapshot.get("settled", np.zeros_like(self.settled))
        self.stats = PhysicsStats(*(int(v) for v in snapshot["stats"]))
        # What each hand last felt follows from its state, pose and touch bits (as ``act`` found it).
        self._last = [
            self._observe(b, contacts=tuple(int(c) for c in self.contacts[b])) if self.poses[b] is not None else None
            for b in range(self.batch_size)
        ]

    # -- placing -----------------------------------------------------------------------------

    def place(
        self,
        states: Sequence[HandState],
        rows: Sequence[int] | None = None,
        jitter: np.random.Generator | None = None,
    ) -> list[Outcome]:
        """Put hands at the nominal poses of discrete states, pressed on, and let them settle.

        With ``jitter``, each hand starts slightly off its pose (``MotionConfig.jitter_*``) and
        settles from there: the perturbed starts of a physics-checked table.
        """
        rows = list(range(self.batch_size)) if rows is None else list(rows)
        if len(rows) != len(states):
            raise ValueError(f"{len(states)} states for {len(rows)} hands")
        return self.place_poses([nominal_pose(s, self.cell, self.pad_half) for s in states], rows, jitter)

    def place_poses(
        self, poses: Sequence[Pose], rows: Sequence[int], jitter: np.random.Generator | None = None
    ) -> list[Outcome]:
        """Put hands ``rows`` at commanded ``poses``, pressed on, and let them settle."""
        mc = self.config.motion
        n_read = self._n_read
        n_settle = max(n_read + 1, round(mc.settle_time / self.config.scene.timestep))
        out = []
        for b, pose in zip(rows, poses, strict=True):
            if self.since_placed[b, 0] and not self.since_placed[b, 1]:
                self.stats.placements_refused += 1  # a dead end: nothing it tried there was allowed
            self.since_placed[b] = 0
            self.stats.placements += 1
            m, press = self._settling(b)
            d = self._data_of(m)
            mujoco.mj_resetData(m, d)
            seen = self.placement.to_world(pose)
            pos, quat, hinge = seen.pos - mc.press * seen.rot[:, 2], seen.quat(), pose.hinge
            if jitter is not None:
                shift = jitter.uniform(-1, 1, size=2) * mc.jitter_position
                pos = pos + seen.rot[:, 0] * shift[0] + seen.rot[:, 1] * shift[1]
                turn = np.zeros(4)
                mujoco.mju_axisAngle2Quat(turn, seen.rot[:, 2].copy(), jitter.uniform(-1, 1) * mc.jitter_rotation)
                mujoco.mju_mulQuat(quat, turn, quat.copy())
                hinge = hinge + jitter.uniform(-1, 1) * mc.jitter_rotation
            d.qpos[self._root : self._root + 3] = pos
            d.qpos[self._root + 3 : self._root + 7] = quat
            if self.FINGER:
                d.qpos[self._bend] = hinge
            self._hold(d, pose, press)
            m, d, press = self._settle(b, m, d, pose, n_settle - n_read)
            readings = np.empty((n_read, m.nsensordata))  # read as after an action: over the settle's last read_time
            for k in range(n_read):
                mujoco.mj_step(m, d)
                readings[k] = d.sensordata
            readings = self._sensed(np.array([b]), readings[None])[0]
            touch = readings[:, self._touch_index].mean(axis=0)
            self.placed_readings = readings
            self.touch_placed[b] = touch
            self.stats.physics_steps += n_settle
            mujoco.mj_getState(m, d, self.state[b], STATE)
            self._good[b] = self.state[b]
            self.settled[b] = self._settled_error(b, d, pose, press)
            self.poses[b] = self._pose_after(b, pose, None)
            obs = self._observe(b, contacts=tuple(int(t > mc.touch_threshold) for t in touch))
            self._last[b] = obs
            self.contacts[b] = obs.contacts
            out.append(obs)
        return out

    def _settling(self, b: int) -> tuple[mujoco.MjModel, float]:
        """The model a hand put down starts to settle in, and how deep (m) its palm servo presses."""
        return self.models[b], self.config.motion.press

    def _settle(
        self, b: int, m: mujoco.MjModel, d: mujoco.MjData, pose: Pose, n: int
    ) -> tuple[mujoco.MjModel, mujoco.MjData, float]:
        """Let hand ``b``, put down at ``pose`` and held in ``m``, settle for ``n`` physics steps;
        the model and data it ends in and its palm servo's press (m). On a box, held as put down."""
        mujoco.mj_step(m, d, nstep=n)
        return m, d, self.config.motion.press

    def _data_of(self, m: mujoco.MjModel) -> mujoco.MjData:
        """The placements' scratch data of model ``m``."""
        if id(m) not in self._data:
            self._data[id(m)] = mujoco.MjData(m)
        return self._data[id(m)]

    def _settled_error(self, b: int, d: mujoco.MjData, pose: Pose, press: float) -> np.ndarray:
        """Position (cells), orientation and hinge (rad) errors of a held hand against its hold targets."""
        sensed = d.sensordata[self._pose_index]
        held = np.array([0.0, 0.0, -press])
        hinge = abs(float(d.sensordata[self._hinge_index]) - pose.hinge) if self.FINGER else 0.0
        return np.array([np.linalg.norm(sensed[0:3] - held) / self.cell, np.linalg.norm(sensed[3:6]), hinge])

    def resting(self, b: int) -> bool:
        """Whether hand ``b`` settled, when placed, within the tracking limits of its commanded pose.
        If not, the first step of every action reads as blocked: nothing can be done from there."""
        mc = self.config.motion
        limits = np.array([mc.blocked_position, mc.blocked_rotation, mc.blocked_hinge])
        return bool((self.settled[b] <= limits).all())

    def _hold(self, d: mujoco.MjData, pose: Pose, press: float | None = None) -> None:
        """Servo targets that hold ``pose``: the anchor on it, the palm pressed on (``press``, m;
        default the stiff servo's), the finger resting."""
        mc = self.config.motion
        seen = self.placement.to_world(pose)
        d.mocap_pos[0], d.mocap_quat[0] = seen.pos, seen.quat()
        d.ctrl[:] = 0.0
        d.ctrl[2] = -(mc.press if press is None else press)
        if self.FINGER:
            d.ctrl[6] = pose.hinge + mc.finger_bias

    # -- acting ------------------------------------------------------------------------------

    def _plan(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Pose]]:
        """Per hand: controls ``[n, nu + 7]`` (servo targets with feed-forward, then the anchor's
        pose), servo targets ``[n, nu]`` in the anchor frame, and the commanded pose after."""
        mc, nu = self.config.motion, self._nu
        ctrl = np.zeros((len(rows), self.n_steps, nu + 7))
        ends = []
        for i, (b, a) in enumerate(zip(rows, actions, strict=True)):
            pose = self.poses[b]
            assert pose is not None, "place the hand before acting"
            ctrl[i, :, :nu] = self._ctrl[a]
            if self.FINGER:
                ctrl[i, :, 6] += pose.hinge + mc.finger_bias
            seen = self.placement.to_world(pose)
            ctrl[i, :, nu : nu + 3] = seen.pos
            ctrl[i, :, nu + 3 : nu + 7] = seen.quat()
            ends.append(compose(pose, self._traj[a]))
        return ctrl, self._targets[actions], ends

    def _models(self, rows: np.ndarray, acts: np.ndarray, step: int) -> list[mujoco.MjModel]:
        """The model each hand's motion runs in from physics step ``step`` on (a cut: ``_cuts``);
        on a box, its scene throughout."""
        return [self.models[b] for b in rows]

    def _rollout(
        self, models: list[mujoco.MjModel], start: np.ndarray, ctrl: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        datas = self._rollout_data
        before = [[d.warning[w].number for w in WATCHED_WARNINGS] for d in datas]
        k, n = ctrl.shape[:2]
        cold = np.zeros((k, self.models[0].nv))  # no warm start from another hand's motion
        states = np.empty((k, n, self.nstate))
        sensors = np.empty((k, n, self.models[0].nsensordata))
        # The shapes are ours and right: the wrapper's checks and tiling cost more than a short piece.
        self._pool.rollout(
            list(models),
            datas,
            np.ascontiguousarray(start),
            np.ascontiguousarray(ctrl),
            control_spec=CONTROL,
            initial_warmstart=cold,
            state=states,
            sensordata=sensors,
            nstep=n,
            chunk_size=1,
            skip_checks=True,
        )
        warned = [[d.warning[w].number for w in WATCHED_WARNINGS] for d in datas] != before
        self.stats.physics_steps += len(models) * ctrl.shape[1]
        return states, sensors, warned

    def _sensed(self, hands: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """What hands ``hands`` sense of their sensors' ``readings`` ``[k, t, nsensordata]``:
        the readings themselves, or with ``PhysicsConfig.noise`` added (each hand its own draws)."""
        if self._noise_sd is None:
            return readings
        noisy = readings.copy()
        for j, b in enumerate(hands.tolist()):
            noisy[j] += self._noise[b].normal(size=readings.shape[1:]) * self._noise_sd
        return noisy

    def _pose_errors(self, idx: np.ndarray, sensors: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per hand (positions ``idx`` in this action's rows) and step, the palm servos' position
        error ``[..., 3]`` (m) and orientation error ``[...]`` (rad) against their targets."""
        pose = sensors[..., self._pose_index]
        return pose[..., 0:3] - targets[..., 0:3], np.linalg.norm(pose[..., 3:6] - targets[..., 3:6], axis=-1)

    def _tracking_error(
        self, idx: np.ndarray, sensors: np.ndarray, targets: np.ndarray, hinge0: np.ndarray
    ) -> np.ndarray:
        """Per hand (positions ``idx`` in this action's rows), whether the servos lost track
        (blocked) at any step of ``sensors``."""
        mc = self.config.motion
        e_pos, e_rot = self._pose_errors(idx, sensors, targets)
        e_pos = np.linalg.norm(e_pos, axis=-1).max(axis=-1) / self.cell
        blocked = (e_pos > mc.blocked_position) | (e_rot.max(axis=-1) > mc.blocked_rotation)
        if self.FINGER:
            e_hinge = np.abs(sensors[..., self._hinge_index] - (hinge0[:, None] + targets[..., 6])).max(axis=-1)
            blocked |= e_hinge > mc.blocked_hinge
        return blocked

    def _settled(self, idx: np.ndarray, sensed: np.ndarray, targets: np.ndarray, hinge0: np.ndarray) -> np.ndarray:
        """Per hand (positions ``idx`` in this action's rows), whether it has settled at its target
        over the last ``settled_steps`` of sensor rows ``sensed`` ``[k, t, nsensordata]`` (the
        servo targets ``targets`` ``[k, t, nu]`` of those steps): the palm's and finger's speeds,
        the palm's spin and every servo's tracking error under ``MotionConfig``'s tolerances, at
        every one of those steps; and each pad's touch, over the ``read_time`` its bit is read
        from, firmly on or off at every step (``settled_touch``). The hand's own senses only."""
        mc, s, k = self.config.motion, self._s, self.config.motion.settled_steps
        touch = sensed[:, -self._n_read :, self._touch_index]  # what the touch bits will be read from
        firm = ((touch > mc.settled_touch * mc.touch_threshold).all(axis=1)
                | (touch < mc.touch_threshold / mc.settled_touch).all(axis=1)).all(axis=1)  # fmt: skip
        sensed, targets = sensed[:, -k:], targets[:, -k:]
        speed = np.linalg.norm(sensed[..., s["palm_vel"]], axis=-1) / self.cell
        spin = np.linalg.norm(sensed[..., s["palm_gyro"]], axis=-1)
        e_pos, e_rot = self._pose_errors(idx, sensed, targets)
        calm = (speed <= mc.settled_speed) & (spin <= mc.settled_spin)
        calm &= (np.linalg.norm(e_pos, axis=-1) / self.cell <= mc.settled_error) & (e_rot <= mc.settled_error)
        if self.FINGER:
            calm &= np.linalg.norm(sensed[..., s["finger_vel"]], axis=-1) / self.cell <= mc.settled_speed
            hinge = sensed[..., self._hinge_index] - (hinge0[:, None] + targets[..., 6])
            calm &= np.abs(hinge) <= mc.settled_hinge
        return calm.all(axis=1) & firm

    def _may_end_early(self, idx: np.ndarray) -> np.ndarray:
        """Per hand (positions ``idx`` in this action's rows), whether its hold may end once it
        has settled: on a box, every motion's."""
        return np.ones(len(idx), bool)

    def last_readings(self, positions: np.ndarray, k: int) -> np.ndarray:
        """The last ``k`` sensor rows ``[n, k, nsensordata]`` each motion of the last ``act`` ran
        (hands at ``positions`` of its rows; a settled hand's hold ends early: ``ran``)."""
        rows = self.ran[positions][:, None] - k + np.arange(k)
        return self.readings[1][np.asarray(positions)[:, None], rows]

    def _cuts(self, i: int, action: int) -> tuple[int, ...]:
        """The physics steps, within ``action`` of the hand at position ``i`` of this action's
        rows, after which the controller reads its sensors and may steer the rest of the motion
        (``_steer``); the first is the early check. They depend on the hand's own action and
        state only, so that batch mates change no bit of its motion (each piece of a motion
        starts with a cold solver)."""
        return (self._n_early,)

    def _steer(
        self, live: np.ndarray, rows: np.ndarray, acts: np.ndarray, step: int, sensed: np.ndarray, state: np.ndarray
    ) -> None:
        """Change the controls ``self._ctrl_now``, servo targets ``self._targets_now`` and planned
        end poses ``self._ends_now`` of the moving hands (positions ``live`` in this action's
        ``rows``) from ``step`` on, given the sensor readings ``sensed`` ``[k, step, nsensordata]``
        of the steps so far and the physics state ``state`` ``[k, nstate]`` after it (of which the
        controller reads the hand's own joints only: proprioception). A box hand's motions are
        open loop: nothing changes."""

    def skin(self, sensed: np.ndarray) -> np.ndarray:
        """The palm's skin (the ``palm_contact`` sensor) over sensor rows ``sensed``
        ``[k, t, nsensordata]``: every contact slot of every step, ``[k, t * slots, CONTACT_DATA]``
        (found, force with the normal first, point, normal; zeros in an empty slot)."""
        k, t = sensed.shape[:2]
        return sensed[:, :, self._skin].reshape(k, t * self._skin_slots, CONTACT_DATA)

    def _classify(self, features: SlipFeatures) -> int:
        """The slip event of a motion's features (``haptics.physics.slip.classify``)."""
        return classify(features, self.config.slip)

    def _pose_after(self, b: int, planned: Pose, i: int | None) -> Pose:
        """The commanded pose of hand ``b`` after an allowed action (position ``i`` in this
        action's rows; None after a placement) planned to end at ``planned``. On a box, the
        plan: its quarter-cell grid of poses is exact."""
        return planned

    def _moved(self, rows: np.ndarray, moved: np.ndarray) -> None:
        """After an action, once for the batch: the hands at positions ``moved`` of ``rows`` were
        allowed and now stand at ``self.poses``; their readings are in ``self.readings``. On a
        box, nothing more to do."""

    def act(self, actions: np.ndarray, active: np.ndarray | None = None) -> list[Outcome | None]:
        """Try ``actions[b]`` on each active hand; inactive hands get None and do not move."""
        actions = np.asarray(actions, dtype=np.int64)
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        rows = np.flatnonzero(active)
        out: list[Outcome | None] = [None] * self.batch_size
        if rows.size == 0:
            return out
        acts = actions[rows]
        ctrl, targets, ends = self._plan(rows, acts)
        self._ctrl_now, self._targets_now, self._ends_now = ctrl, targets, ends  # what ``_steer`` changes
        hinge0 = np.array([self.poses[b].hinge for b in rows])
        start = self.state[rows]
        n1 = self._n_early
        sensors = np.full((len(rows), self.n_steps, self.models[0].nsensordata), np.nan)
        ran = np.full(len(rows), self.n_steps)  # physics steps each motion ran
        blocked = np.zeros(len(rows), bool)
        final = start.copy()
        paths: list[list[np.ndarray]] = [[] for _ in rows]
        warned = False
        schedules: dict[tuple[tuple[int, ...], bool], list[int]] = {}
        may_settle = self._may_end_early(np.arange(len(rows)))
        for i, a in enumerate(acts.tolist()):  # hands with the same pieces are stepped together
            own = tuple(sorted({c for c in self._cuts(i, a) if 0 < c < self.n_steps}))
            schedules.setdefault((own, bool(may_settle[i])), []).append(i)
        for (own, settles), group in schedules.items():
            live, done = np.array(group), 0  # the hands still moving
            cuts = sorted(set(own) | ({self._n_settle} if settles else set()) | {self.n_steps})
            for cut in cuts:
                if done in own:  # the controller's own cuts (not the settle check) steer
                    self._steer(live, rows, acts, done, sensors[live, :done], final[live])
                models = self._models(rows[live], acts[live], done)
                states, part, w = self._rollout(models, final[live], ctrl[live, done:cut])
                warned |= w
                sensors[live, done:cut] = self._sensed(rows[live], part)
                final[live] = states[:, -1]
                for j, i in enumerate(live.tolist()):
                    paths[i].append(states[j])
                if done < n1 <= cut:  # the early check: blocked hands stop here
                    blocked[live] = self._tracking_error(live, part, targets[live, done:cut], hinge0[live])
                    kept = ~blocked[live] & np.isfinite(states[:, -1]).all(axis=1)
                    ran[live[~kept]] = cut
                    live = live[kept]
                if settles and cut == self._n_settle and live.size:  # settled hands end their hold here
                    calm = self._settled(live, sensors[live, :cut], targets[live, :cut], hinge0[live])
                    calm &= self._may_end_early(live)
                    ran[live[calm]] = cut
                    live = live[~calm]
                done = cut
                if not live.size:
                    break
        moved = np.flatnonzero(~blocked & np.isfinite(final).all(axis=1))
        for end in np.unique(ran[moved]).tolist():  # the rest of each motion, as far as it ran
            idx = moved[ran[moved] == end]
            if n1 < end:
                blocked[idx] = self._tracking_error(idx, sensors[idx, n1:end], targets[idx, n1:end], hinge0[idx])
        self.readings = (rows, sensors)
        self.ran = ran
        mc, s = self.config.motion, self._s
        features_of: dict[int, SlipFeatures] = {}
        moved_now: list[int] = []
        for i, b in enumerate(rows):
            self.stats.actions += 1
            self.since_placed[b, 0] += 1
            fault = not (np.isfinite(final[i]).all() and np.isfinite(sensors[i, :n1]).all())
            if warned and not fault:
                # A warning names no trajectory: re-check this one's state for a reset or a jump.
                fault = bool(np.abs(final[i] - start[i]).max() > 10 * self.cell)
            if fault:
                self.stats.faults += 1
                self.state[b] = self._good[b]  # the last state the sensors vouched for
                out[b] = self._refused(b, "fault")
                continue
            if blocked[i]:
                self.stats.blocked += 1
                out[b] = self._refused(b, "blocked")
                continue
            end = int(ran[i])
            tail = sensors[i, end - self._n_read : end]
            contacts = tuple(int(f > mc.touch_threshold) for f in tail[:, self._touch_index].mean(axis=0))
            if not any(contacts):
                self.stats.lost_contact += 1
                out[b] = self._refused(b, "lost_contact")
                continue
            self.state[b] = self._good[b] = final[i]
            self.poses[b] = self._pose_after(b, ends[i], i)
            if self.FINGER:
                # The measured angle before the move (the state vector is time, then qpos), then per step.
                hinge = np.concatenate([[start[i][1 + self._bend]], sensors[i, :end, s["bend"]][:, 0]])
                finger_vel = sensors[i, :end, s["finger_vel"]]
            else:
                hinge, finger_vel = np.zeros(end + 1), np.zeros((end, 3))
            features = integrate(
                sensors[i, :end, s["palm_vel"]],
                sensors[i, :end, s["palm_gyro"]],
                finger_vel,
                hinge,
                self.config.scene.timestep,
                self.cell,
                palm_counted=bool(self.contacts[b, 0] or contacts[0]),
                finger_counted=self.FINGER and bool(self.contacts[b, 1] or contacts[1]),
            )
            features_of[int(b)] = features
            obs = self._observe(b, contacts=contacts)
            self._last[b] = obs
            self.contacts[b] = contacts
            self.stats.allowed += 1
            self.since_placed[b, 1] += 1
            out[b] = dataclasses.replace(obs, allowed=True, reason="moved", slip=self._classify(features))
            moved_now.append(i)
        self._moved(rows, np.array(moved_now, dtype=np.int64))
        if self.traced is not None and active[self.traced]:
            i = int(np.flatnonzero(rows == self.traced)[0])
            path = np.concatenate(paths[i])
            b, done = self.traced, out[self.traced]
            self.frames.append(
                Frame(
                    action=int(acts[i]),
                    reason=done.reason,
                    slip=int(done.slip),
                    features=features_of.get(b),
                    states=np.concatenate([path[:: self.frame_every], path[-1:]]),
                    final=self.state[b].copy(),
                    duration=len(path) * self.config.scene.timestep,
                )
            )
        return out

    # -- for observers ---------------------------------------------------------------------

    def _scratch_data(self, b: int) -> mujoco.MjData:
        m = self.models[b]
        if id(m) not in self._scratch:
            self._scratch[id(m)] = mujoco.MjData(m)
        return self._scratch[id(m)]

    @property
    def pad_half_sizes(self) -> np.ndarray:
        """``[n_pads, 3]`` half sizes of the palm and finger pads (box geoms)."""
        return self.models[0].geom_size[self._pads].copy()

    def pad_poses(self, b: int, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions ``[k, n_pads, 3]`` and quaternions ``[k, n_pads, 4]`` (MuJoCo's w, x, y,
        z) of hand ``b``'s palm and finger pads in each of ``states``."""
        m, d = self.models[b], self._scratch_data(b)
        pos = np.zeros((len(states), self.n_pads, 3))
        quat = np.zeros((len(states), self.n_pads, 4))
        for k, st in enumerate(states):
            mujoco.mj_setState(m, d, st, STATE)
            mujoco.mj_kinematics(m, d)
            for j, g in enumerate(self._pads):
                pos[k, j] = d.geom_xpos[g]
                mujoco.mju_mat2Quat(quat[k, j], d.geom_xmat[g])
        return pos, quat

    def pose_data(self, d: mujoco.MjData, state: HandState) -> None:
        """Set ``d`` (of this batch's models) to the nominal pose of ``state``, kinematics done."""
        m = self.models[0]
        pose = self.placement.to_world(nominal_pose(state, self.cell, self.pad_half))
        mujoco.mj_resetData(m, d)
        d.qpos[self._root : self._root + 3] = pose.pos
        d.qpos[self._root + 3 : self._root + 7] = pose.quat()
        if self.FINGER:
            d.qpos[self._bend] = pose.hinge
        mujoco.mj_kinematics(m, d)

    def nominal_pad_poses(self, b: int, state: HandState) -> tuple[np.ndarray, np.ndarray]:
        """Pad poses ``[n_pads, 3]``, ``[n_pads, 4]`` of hand ``b`` placed at the nominal pose of ``state``
        (no physics: where a world without it draws the hand)."""
        d = self._scratch_data(b)
        self.pose_data(d, state)
        quat = np.zeros((self.n_pads, 4))
        for j, g in enumerate(self._pads):
            mujoco.mju_mat2Quat(quat[j], d.geom_xmat[g])
        return d.geom_xpos[self._pads].copy(), quat

    def contact_forces(self, b: int, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points ``[c, 3]`` and forces on the hand ``[c, 3]`` (world frame, N) of hand ``b``'s pad
        contacts with the object in ``state``, the servos holding its current pose."""
        m, d = self.models[b], self._scratch_data(b)
        mujoco.mj_setState(m, d, state, STATE)
        self._hold(d, self.poses[b])
        mujoco.mj_forward(m, d)
        con = d.contact
        g1, g2 = np.asarray(con.geom1), np.asarray(con.geom2)
        pad1, pad2 = self._is_pad[g1], self._is_pad[g2]
        # a pad against the object or a patch, in the solver (sensed-only patch contacts carry no force)
        rows = np.flatnonzero((pad1 != pad2) & (np.asarray(con.efc_address) >= 0))
        forces = np.zeros((len(rows), 3))
        f6 = np.zeros(6)
        frames = np.asarray(con.frame).reshape(-1, 3, 3)
        for k, i in enumerate(rows.tolist()):
            mujoco.mj_contactForce(m, d, i, f6)
            forces[k] = frames[i].T @ f6[:3]  # on geom2, from geom1
        forces[pad1[rows]] *= -1.0  # the force on the pad
        return np.asarray(con.pos)[rows].copy(), forces

    def object_mesh(self, b: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The object's mesh as MuJoCo collides it: world vertices ``[v, 3]`` and faces ``[f, 3]``
        (MuJoCo re-centres a mesh's vertices and moves the geom to compensate)."""
        m, d = self.models[b], self._scratch_data(b)
        mujoco.mj_resetData(m, d)
        mujoco.mj_kinematics(m, d)
        g = self._object_geom
        mesh = int(m.geom_dataid[g])
        v0, nv = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        f0, nf = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
        local = m.mesh_vert[v0 : v0 + nv].astype(np.float64)
        world = local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        return world, m.mesh_face[f0 : f0 + nf].astype(np.int64).copy()

    def _refused(self, b: int, reason: str) -> Outcome:
        """The hand stays where it was (its state is restored), and so does what it feels."""
        return dataclasses.replace(self._last[b], allowed=False, reason=reason, slip=NONE)

    # -- sensing -----------------------------------------------------------------------------

    def _square_at(self, point: np.ndarray) -> int | None:
        """The square whose face holds ``point`` (object frame), or None."""
        if isinstance(self.obj, Polycube):
            return self._polycube_square_at(point)
        size = np.array(self.obj.size, dtype=np.float64) * self.cell
        best = None
        for axis in range(3):
            for plane, sign in ((0.0, -1), (size[axis], 1)):
                dist = abs(point[axis] - plane)
                if dist < CONTACT_TOLERANCE and (best is None or dist < best[0]):
                    best = (dist, axis, sign)
        if best is None:
            return None
        _, axis, sign = best
        centre = np.floor(point / self.cell).astype(int) * 2 + 1
        centre = np.clip(centre, 1, np.array(self.obj.doubled) - 1)
        centre[axis] = self.obj.doubled[axis] if sign > 0 else 0
        return self.obj.location_at((int(centre[0]), int(centre[1]), int(centre[2])))

    def _polycube_square_at(self, point: np.ndarray) -> int | None:
        if not hasattr(self, "_square_centres"):
            self._square_centres = (
                np.array([loc.centre for loc in self.obj.locations], dtype=np.float64) * self.cell / 2
            )
            self._square_normals = np.array([face_normal(loc.face) for loc in self.obj.locations], dtype=np.float64)
        offset = point - self._square_centres
        off_plane = np.abs((offset * self._square_normals).sum(axis=1))
        in_plane = np.abs(offset - (offset * self._square_normals).sum(axis=1)[:, None] * self._square_normals).max(
            axis=1
        )
        ok = (off_plane < CONTACT_TOLERANCE) & (in_plane <= self.cell / 2 + CONTACT_TOLERANCE)
        if not ok.any():
            return None
        return int(np.flatnonzero(ok)[np.argmin(off_plane[ok] + in_plane[ok] * 1e-3)])

    def _observe(self, b: int, contacts: tuple[int, int] | None = None) -> Outcome:
        """Contacts, landmarks and ground truth of hand ``b`` in its current state."""
        m = self.models[b]
        d = self._data[id(m)]
        mujoco.mj_setState(m, d, self.state[b], STATE)
        self._hold(d, self.poses[b])
        mc = self.config.motion
        if contacts is not None:  # the touch bits came from the motion: poses and contacts suffice
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
        else:
            mujoco.mj_forward(m, d)
            contacts = tuple(int(f > mc.touch_threshold) for f in d.sensordata[self._touch_index])
        con = d.contact
        g1, g2 = np.asarray(con.geom1), np.asarray(con.geom2)
        pad = np.where(self._is_pad[g1], g1, g2)
        other = np.where(pad == g1, g2, g1)
        landmark_of = self._landmark_of[b]
        on_object = self._is_pad[pad] & (self._is_object[other] | (landmark_of[other] >= 0))
        touched = sorted(set(landmark_of[other[on_object]].tolist()) - {-1})
        location = None
        for geom, touching in zip(self._pads.tolist(), contacts, strict=True):
            mine = on_object & (pad == geom)
            if touching and mine.any():
                location = self._square_at(self.placement.to_object(np.asarray(con.pos)[mine].mean(axis=0)))
                if location is not None:
                    break
        palm = d.site_xpos[self._palm_site].copy()
        hinge = float(d.qpos[self._bend]) if self.FINGER else 0.0
        measured = measured_state(
            self.placement.to_object(palm),
            self.placement.rot.T @ d.site_xmat[self._palm_site].reshape(3, 3),
            hinge,
            self.cell,
            self.pad_half,
        )
        return Outcome(
            allowed=True,
            reason="placed",
            slip=NONE,
            bent=int(hinge > np.pi / 4) if self.FINGER else None,
            contacts=contacts,
            landmarks=tuple(touched),
            location=location,
            measured=measured,
            palm_position=palm,
        )
