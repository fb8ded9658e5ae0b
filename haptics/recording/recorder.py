"""Recordings of runs as rerun ``.rrd`` files: the hand on the object, contacts, slip events,
MSOM activity and hit maps, learning curves.

A ``Recorder`` observes both sides of the loop and steers neither: it reads the world (the
object, the traced hand's motions and contacts, the ground truth) and what the learner shows
it (``learning.explore.StepView``: x(t), the MSOM pattern and winner, the scores, the hit
map). Dense channels are buffered and sent as columns (``send_columns``), a few hundred steps
at a time, so that recording costs little. Entity paths (documented in the README):

    world/object                    the object mesh as MuJoCo collides it (static)
    world/object/squares            outline of every location square (static)
    world/object/landmarks          the recorded hand's landmark patches (static)
    world/hand/palm, world/hand/finger
                                    pad boxes, posed over time (physics: along every motion)
    world/contacts, world/contacts/forces
                                    pad contacts with the object and the force on the hand
    world/location                  the ground-truth square under the hand
    slip/events                     a text log line per attempt: action, outcome, slip event
    slip/<channel>                  what the slip discretiser integrated, per executed action
                                    (``SLIP_CHANNELS``: pad travel in cells, turns in radians)
    input/x                         the input vector x(t), one pixel per component (white: 1)
    msom/activity, msom/winner      the MSOM pattern as a side x side image, the winning unit
    msom/hit_map                    hits per (unit, location), every ``snapshot_every`` steps
    msom/unit_location              each unit's most probable location, coloured by face
    metrics/p_max/*, metrics/d_geodesic/*
                                    sliding-window means (recorded hand, mean over seeds, chance)
    reach/attempts/*, reach/reward/*
                                    per epoch: model and baseline medians over seeds, the optimum

Timelines: ``step`` (exploration steps, or check-physics actions), ``sim_time`` (simulated
seconds, physics worlds) and ``epoch`` (reach). The run's configuration, seeds and package
versions are recording properties.
"""

from __future__ import annotations

import json
import math
import uuid
from pathlib import Path

import numpy as np
import rerun as rr

from haptics.files import BadOutputPath, check_writable
from haptics.objects.box import FACES
from haptics.objects.patches import PatchedMesh
from haptics.physics.hands import PhysicalHands
from haptics.recording.layout import blueprint
from haptics.rules.actions import ARTICULATED
from haptics.versions import versions

FACE_COLOURS = {
    "+x": (230, 75, 60),
    "-x": (120, 35, 30),
    "+y": (80, 180, 80),
    "-y": (30, 90, 40),
    "+z": (70, 130, 230),
    "-z": (30, 50, 120),
}
"""Colour of each face in the unit-location map (light: + faces, dark: - faces)."""
NO_HITS = (0, 0, 0)
PADS = ("palm", "finger")
"""The hand's pads, as the recording names them (the palm-only hand: the palm alone)."""
SLIP_CHANNELS = ("palm_forward", "palm_left", "palm_yaw", "finger_forward", "finger_left", "hinge")
"""What the slip discretiser integrates over a motion: pad travel in cells, turns in radians."""


class BadRecordingPath(BadOutputPath):
    """A recording that cannot be written where it was asked for, or read back."""


def check_path(path: Path) -> Path:
    """A writable ``.rrd`` path (its folder made); raises ``BadRecordingPath`` before any run."""
    path = Path(path)
    if not path.is_dir() and path.suffix != ".rrd":
        raise BadRecordingPath(f"{path}: a recording's name must end in .rrd")
    try:
        return check_writable(path, "recording")
    except BadOutputPath as e:
        raise BadRecordingPath(str(e)) from e


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) quaternions as rerun's (x, y, z, w)."""
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def _square_outline(obj, loc, cell: float) -> np.ndarray:
    """The four corners (and the first again) of a location square, in metres."""
    centre = np.array(loc.centre, dtype=np.float64) * cell / 2
    axis = FACES.index(loc.face) // 2
    t1, t2 = [np.eye(3)[i] * cell / 2 for i in range(3) if i != axis]
    corners = [centre - t1 - t2, centre + t1 - t2, centre + t1 + t2, centre - t1 + t2]
    return np.array([*corners, corners[0]])


class _Columns:
    """Rows of one entity waiting to be sent as columns."""

    def __init__(self):
        self.rows: list = []
        self.steps: list[int] = []
        self.times: list[float] = []

    def add(self, step: int, time: float | None, row) -> None:
        self.steps.append(step)
        self.times.append(np.nan if time is None else time)
        self.rows.append(row)

    def peek(self):
        """The rows waiting, with their steps and times (they stay until ``drop``)."""
        return np.asarray(self.steps, dtype=np.int64), np.asarray(self.times), list(self.rows)

    def drop(self, n: int) -> None:
        """Forget the first ``n`` rows: they have been sent."""
        del self.rows[:n], self.steps[:n], self.times[:n]


class Recorder:
    """Writes one run to ``path``; use it as a context manager so that the file is closed whole
    (also on Ctrl-C). ``hand`` is the hand (batch row) whose motions and MSOM are drawn."""

    def __init__(
        self,
        path: Path,
        command: str,
        properties: dict,
        hand: int = 0,
        flush_every: int = 256,
        snapshot_every: int = 500,
        window: int = 1000,
    ):
        self.path = check_path(path)
        self.command = command
        self.hand = hand
        self.flush_every = flush_every
        self.snapshot_every = snapshot_every
        self.window = window
        self.rec = rr.RecordingStream("haptic-exploration", recording_id=str(uuid.uuid4()), send_properties=True)
        self.rec.save(str(self.path), default_blueprint=blueprint(command))  # a new file: never mixed with another
        self.rec.send_recording_name(f"haptics {command}")
        flat = {k: (v if isinstance(v, int | float | str | bool) else json.dumps(v)) for k, v in properties.items()}
        self.rec.send_property("run", rr.AnyValues(command=command, **flat))
        self.rec.send_property("versions", rr.AnyValues(**{k: v or "not installed" for k, v in versions().items()}))
        self.world = None
        self.hands = None
        self._motions = False
        self.sim_time = 0.0
        self._physics = False
        self._buffers: dict[str, _Columns] = {}
        self._hits: list[np.ndarray] = []
        self._d: list[np.ndarray] = []
        self._steps_done = 0
        self._closed = False

    # -- the world ---------------------------------------------------------------------------

    def attach(self, world, motions: bool = True) -> None:
        """Record ``world``: its object (static), and from now on (``motions``) the recorded
        hand's moves: every motion on a physics world, the discrete state on a table world."""
        self.world = world
        hands = getattr(world, "hands", None)
        if isinstance(hands, PhysicalHands):
            self.attach_hands(hands, world.obj, world.landmarks[self.hand], motions)
        else:  # drawn at the nominal pose of its discrete state, by a hand that never moves
            self._motions = motions
            self.hands = PhysicalHands(world.obj, [world.landmarks[self.hand].tolist()])
            self._static_scene(world.obj, world.landmarks[self.hand])

    def attach_hands(self, hands, obj, landmarks, motions: bool = True) -> None:
        """Record physical hands directly (``check-physics``): hand ``self.hand``'s motions."""
        self._physics, self._motions, self.hands = True, motions, hands
        if motions:
            hands.traced = self.hand
            hands.frames.clear()
        self._static_scene(obj, landmarks)

    def _static_scene(self, obj, landmarks) -> None:
        rec, cell = self.rec, self.hands.cell
        vertices, faces = self.hands.object_mesh(0)
        rec.log(
            "world/object",
            rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces, albedo_factor=(0.75, 0.75, 0.78, 0.6)),
            static=True,
        )
        if isinstance(obj, PatchedMesh):
            self._patches(obj, landmarks, cell)
        else:
            self._squares(obj, landmarks, cell)
        halves = self.hands.pad_half_sizes  # palm and finger, or the palm alone
        for part, half, colour in zip(PADS, halves, ((90, 90, 95), (140, 140, 150)), strict=False):
            rec.log(f"world/hand/{part}", rr.Boxes3D(half_sizes=[half], colors=colour, fill_mode="solid"), static=True)

    def _squares(self, obj, landmarks, cell: float) -> None:
        rec = self.rec
        place = self.hands.placement
        outlines = [place.rot @ _square_outline(obj, loc, cell).T for loc in obj.locations]
        outlines = [(o + place.pos[:, None]).T for o in outlines]
        rec.log(
            "world/object/squares",
            rr.LineStrips3D(outlines, colors=[FACE_COLOURS[loc.face] for loc in obj.locations], radii=0.0006),
            static=True,
        )
        if len(landmarks):
            centres, halves = [], []
            for j in landmarks:
                loc = obj.locations[int(j)]
                axis = FACES.index(loc.face) // 2
                half = np.full(3, 0.45 * cell)
                half[axis] = 0.0005
                centres.append(np.array(loc.centre, dtype=np.float64) * cell / 2)
                halves.append(half)
            q = place.quat()  # w, x, y, z
            rec.log(
                "world/object/landmarks",
                rr.Boxes3D(
                    centers=[place.rot @ c + place.pos for c in centres],
                    half_sizes=halves,
                    quaternions=[rr.Quaternion(xyzw=[q[1], q[2], q[3], q[0]])] * len(centres),
                    colors=(250, 170, 30),
                    fill_mode="solid",
                ),
                static=True,
            )
        centres = np.array([loc.centre for loc in obj.locations], dtype=np.float64) * cell / 2
        self._centres = centres @ place.rot.T + place.pos
        self._face_of = [loc.face for loc in obj.locations]

    def _patches(self, obj, landmarks, cell: float) -> None:
        """A curved object's patch borders, coloured by the face each patch looks towards."""
        fine, place = obj.mesh, self.hands.placement
        pairs = fine.face_adjacency
        border = obj.face_patch[pairs[:, 0]] != obj.face_patch[pairs[:, 1]]
        edges = (fine.vertices * cell @ place.rot.T + place.pos)[fine.face_adjacency_edges[border]]
        colours = [FACE_COLOURS[obj.faces_of[p]] for p in obj.face_patch[pairs[border, 0]]]
        self.rec.log("world/object/squares", rr.LineStrips3D(edges, colors=colours, radii=0.0004), static=True)
        if len(landmarks):
            self.rec.log(
                "world/object/landmarks",
                rr.Points3D(
                    (obj.centres[np.asarray(landmarks, dtype=int)] * cell) @ place.rot.T + place.pos,
                    colors=(250, 170, 30),
                    radii=0.004,
                ),
                static=True,
            )
        self._centres = obj.centres * cell @ place.rot.T + place.pos
        self._face_of = list(obj.faces_of)

    def _buffer(self, name: str) -> _Columns:
        if name not in self._buffers:
            self._buffers[name] = _Columns()
        return self._buffers[name]

    def world_step(self, step: int) -> None:
        """Take what the world did since the last call: the traced hand's motions (physics) or
        its new discrete state (tables)."""
        if self.hands is None or not self._motions:
            return
        if not self._physics:
            state = self.world.table.states[int(self.world.state[self.hand])]
            pos, quat = self.hands.nominal_pad_poses(0, state)
            self._buffer("pose").add(step, None, (pos, quat))
            return
        names = ARTICULATED.names  # the physical hand's actions
        frames, self.hands.frames = self.hands.frames, []
        for f in frames:
            pos, quat = self.hands.pad_poses(self.hand, f.states)
            dt = f.duration / max(1, len(f.states) - 1)
            for k in range(len(f.states)):
                self._buffer("pose").add(step, self.sim_time + k * dt, (pos[k], quat[k]))
            self.sim_time += f.duration
            felt = names[f.slip] if f.slip >= 0 else "none"
            self._buffer("events").add(step, self.sim_time, f"{names[f.action]}: {f.reason}, felt as {felt}")
            if f.features is not None:
                ft = f.features
                row = (
                    float(ft.palm_travel[0]),
                    float(ft.palm_travel[1]),
                    float(ft.palm_turn[2]),
                    float(ft.finger_travel[0]),
                    float(ft.finger_travel[1]),
                    float(ft.hinge_change),
                )
                self._buffer("slip").add(step, self.sim_time, row)
                points, forces = self.hands.contact_forces(self.hand, f.final)
                self._buffer("contacts").add(step, self.sim_time, (points, forces))

    def check_action(self, k: int, state: int, action: str, expected: dict, got: dict) -> None:
        """One action of a check-physics walk and whether physics agreed with the rules."""
        self.world_step(k)
        agree = all(expected[key] == got.get(key) for key in set(expected) - {"reason"})
        text = f"state {state} {action}: " + ("agrees" if agree else f"DISAGREES: expected {expected}, got {got}")
        self._buffer("check").add(k, self.sim_time, (text, agree))
        self._steps_done += 1
        if self._steps_done % self.flush_every == 0:
            self.flush()

    # -- the learner -------------------------------------------------------------------------

    def explore_step(self, view) -> None:
        """``learning.explore.Observer``: one scored exploration step."""
        b, t = self.hand, view.step
        self.world_step(t)
        time = self.sim_time if self._physics else None
        self._buffer("x").add(t, time, view.x[b].astype(np.float32))
        self._buffer("activity").add(t, time, view.pattern[b].astype(np.float32))
        self._buffer("winner").add(t, time, float(view.winner[b]))
        self._buffer("location").add(t, time, int(view.location[b]))
        self._hits.append(np.array([view.hit[b], view.hit.mean()]))
        self._d.append(np.array([view.d_geodesic[b], view.d_geodesic.mean()]))
        self._buffer("scores").add(t, time, None)
        self._steps_done += 1
        if (t + 1) % self.snapshot_every == 0:
            self.snapshot(view.hit_map.counts[b], t)
        if self._steps_done % self.flush_every == 0:
            self.flush()

    def identify_objects(self, names) -> None:
        """The objects of an identification, in the order of the beliefs to come."""
        self._objects = [str(n) for n in names]

    def identify_step(self, step: int, belief: np.ndarray, tried: str) -> None:
        """``learning.identify.Observer``: one try of the recorded trial (hand ``self.hand``) and
        the belief over objects after it."""
        self.world_step(step)
        time = self.sim_time if self._physics else None
        self._buffer("belief").add(step, time, np.asarray(belief, dtype=np.float64))
        self._buffer("tries").add(step, time, tried)
        self._steps_done += 1
        if self._steps_done % self.flush_every == 0:
            self.flush()

    def chance(self, p_max: float, d_geodesic: float) -> None:
        """The chance levels drawn beside the curves."""
        self._chance = (p_max, d_geodesic)

    def snapshot(self, counts: np.ndarray, step: int) -> None:
        """The hit map ``[units, locations]`` and the unit-location map, at ``step``."""
        self.rec.set_time("step", sequence=step)
        self.rec.log("msom/hit_map", rr.Tensor(counts, dim_names=["unit", "location"]))
        side = math.isqrt(counts.shape[0])
        colours = np.array(
            [FACE_COLOURS[self._face_of[int(np.argmax(row))]] if row.sum() else NO_HITS for row in counts],
            dtype=np.uint8,
        ).reshape(side, side, 3)
        self.rec.log("msom/unit_location", rr.Image(colours))
        self.rec.reset_time()

    def reach_curves(
        self, attempts: np.ndarray, reward: np.ndarray, base_attempts: np.ndarray, base_reward: np.ndarray, optimum: int
    ) -> None:
        """Per-epoch attempts and reward ``[B, epochs]`` of model and baseline (medians over seeds)."""
        epochs = np.arange(1, attempts.shape[1] + 1)
        index = [rr.TimeColumn("epoch", sequence=epochs)]
        series = {
            "reach/attempts/model": np.median(attempts, axis=0),
            "reach/attempts/baseline": np.median(base_attempts, axis=0),
            "reach/attempts/optimum": np.full(len(epochs), float(optimum)),
            "reach/attempts/hand": attempts[self.hand].astype(np.float64),
            "reach/reward/model": np.median(reward, axis=0),
            "reach/reward/baseline": np.median(base_reward, axis=0),
        }
        for path, values in series.items():
            self.rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values))

    # -- sending -----------------------------------------------------------------------------

    def _index(self, steps: np.ndarray, times: np.ndarray) -> list:
        index = [rr.TimeColumn("step", sequence=steps)]
        if self._physics and np.isfinite(times).all():
            index.append(rr.TimeColumn("sim_time", duration=times))
        return index

    def flush(self) -> None:
        """Send every buffered row. A buffer forgets its rows only once they are sent, so that a
        flush cut short (Ctrl-C) loses nothing: the closing flush sends them again."""
        for name, buf in self._buffers.items():
            if buf.rows:
                steps, times, rows = buf.peek()
                self._send(name, steps, times, rows)
                buf.drop(len(rows))
        keep = max(self.window, 1)
        sent = "scores" not in self._buffers or not self._buffers["scores"].rows
        if sent and len(self._hits) > 4 * keep:  # only the last window is ever needed again
            self._hits, self._d = self._hits[-keep:], self._d[-keep:]

    def _send(self, name: str, steps: np.ndarray, times: np.ndarray, rows: list) -> None:
        """One buffer's rows, as columns of their entities."""
        rec = self.rec
        index = self._index(steps, times)
        if name == "pose":
            pos = np.array([r[0] for r in rows])
            quat = _xyzw(np.array([r[1] for r in rows]))
            for j, part in enumerate(PADS[: pos.shape[1]]):
                cols = rr.Transform3D.columns(translation=pos[:, j], quaternion=quat[:, j])
                rec.send_columns(f"world/hand/{part}", indexes=index, columns=cols)
        elif name == "events":
            rec.send_columns("slip/events", indexes=index, columns=rr.TextLog.columns(text=rows))
        elif name == "slip":
            values = np.array(rows)
            for j, channel in enumerate(SLIP_CHANNELS):
                rec.send_columns(f"slip/{channel}", indexes=index, columns=rr.Scalars.columns(scalars=values[:, j]))
        elif name == "contacts":
            lengths = [len(r[0]) for r in rows]
            points = np.concatenate([r[0] for r in rows]).reshape(-1, 3)
            forces = np.concatenate([r[1] for r in rows]).reshape(-1, 3)
            rec.send_columns(
                "world/contacts",
                indexes=index,
                columns=rr.Points3D.columns(positions=points).partition(lengths),
            )
            rec.send_columns(
                "world/contacts/forces",
                indexes=index,
                columns=rr.Arrows3D.columns(origins=points, vectors=forces * 0.1).partition(lengths),
            )
        elif name == "x":
            values = (np.stack(rows) > 0.5).astype(np.uint8) * 255  # x(t) is 0/1: one pixel a component
            fmt = rr.components.ImageFormat(width=values.shape[1], height=1, color_model="L", channel_datatype="U8")
            cols = rr.Image.columns(buffer=[v.tobytes() for v in values], format=[fmt] * len(rows))
            rec.send_columns("input/x", indexes=index, columns=cols)
        elif name == "activity":
            values = np.stack(rows)
            side = math.isqrt(values.shape[1])
            fmt = rr.components.ImageFormat(width=side, height=side, channel_datatype="F32")
            cols = rr.DepthImage.columns(
                buffer=[v.tobytes() for v in values], format=[fmt] * len(rows), colormap=["viridis"] * len(rows)
            )
            rec.send_columns("msom/activity", indexes=index, columns=cols)
        elif name == "winner":
            rec.send_columns("msom/winner", indexes=index, columns=rr.Scalars.columns(scalars=np.array(rows)))
        elif name == "location":
            cols = rr.Points3D.columns(positions=self._centres[np.array(rows)])
            rec.send_columns("world/location", indexes=index, columns=cols)
        elif name == "check":
            rec.send_columns("check/log", indexes=index, columns=rr.TextLog.columns(text=[r[0] for r in rows]))
            agree = np.array([float(r[1]) for r in rows])
            rec.send_columns("check/agrees", indexes=index, columns=rr.Scalars.columns(scalars=agree))
        elif name == "scores":
            self._send_scores(steps, index)
        elif name == "belief":
            values = np.stack(rows)
            for j, obj in enumerate(self._objects):
                cols = rr.Scalars.columns(scalars=values[:, j])
                rec.send_columns(f"identify/belief/{obj}", indexes=index, columns=cols)
        elif name == "tries":
            rec.send_columns("identify/tries", indexes=index, columns=rr.TextLog.columns(text=rows))

    def _send_scores(self, steps: np.ndarray, index: list) -> None:
        """Sliding-window means of P_max and D_geodesic over the last ``window`` steps."""
        hits, d = np.array(self._hits), np.array(self._d)
        first = len(hits) - len(steps)
        for name, values in (("p_max", hits), ("d_geodesic", d)):
            cum = np.vstack([np.zeros((1, 2)), np.cumsum(values, axis=0)])
            ends = np.arange(first + 1, len(values) + 1)
            starts = np.maximum(0, ends - self.window)
            means = (cum[ends] - cum[starts]) / (ends - starts)[:, None]
            for j, who in enumerate(("hand", "mean")):
                cols = rr.Scalars.columns(scalars=means[:, j])
                self.rec.send_columns(f"metrics/{name}/{who}", indexes=index, columns=cols)
            chance = getattr(self, "_chance", None)
            if chance is not None:
                level = np.full(len(steps), chance[0] if name == "p_max" else chance[1])
                self.rec.send_columns(
                    f"metrics/{name}/chance", indexes=index, columns=rr.Scalars.columns(scalars=level)
                )

    def close(self) -> None:
        """Send what is buffered and close the file (its footer written: ``rerun rrd verify`` passes)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
        finally:
            self.rec.flush()
            self.rec.disconnect()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
