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

import importlib.metadata
import json
import math
import platform
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from haptics.box import FACES
from haptics.patches import PatchedMesh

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
SLIP_CHANNELS = ("palm_forward", "palm_left", "palm_yaw", "finger_forward", "finger_left", "hinge")
"""What the slip discretiser integrates over a motion: pad travel in cells, turns in radians."""

PACKAGES = ("haptic-exploration", "numpy", "torch", "mujoco", "dm-control", "trimesh", "rerun-sdk", "scipy")


class BadRecordingPath(ValueError):
    """A recording that cannot be written where it was asked for."""


def check_path(path: Path) -> Path:
    """A writable ``.rrd`` path (its folder made); raises ``BadRecordingPath`` before any run."""
    path = Path(path)
    if path.is_dir():
        raise BadRecordingPath(f"{path} is a directory; give a file name")
    if path.suffix != ".rrd":
        raise BadRecordingPath(f"{path}: a recording's name must end in .rrd")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "ab"):
            pass
    except OSError as e:
        raise BadRecordingPath(f"cannot write the recording {path}: {e.strerror or e}") from e
    return path


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def blueprint(command: str) -> rrb.Blueprint:
    """The layout a recording opens on: the 3D view, the MSOM panel, the curves."""
    curves = (
        [
            rrb.TimeSeriesView(origin="/reach/attempts", name="attempts per epoch"),
            rrb.TimeSeriesView(origin="/reach/reward", name="reward per epoch"),
        ]
        if command == "reach"
        else [
            rrb.TimeSeriesView(origin="/metrics/p_max", name="P_max"),
            rrb.TimeSeriesView(origin="/metrics/d_geodesic", name="D_geodesic"),
        ]
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="hand and object"),
                rrb.Horizontal(
                    rrb.TimeSeriesView(origin="/slip", name="slip channels"),
                    rrb.TextLogView(origin="/slip/events", name="slip events"),
                ),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="/msom/activity", name="MSOM activity"),
                    rrb.Spatial2DView(origin="/msom/unit_location", name="unit -> location"),
                ),
                rrb.TensorView(origin="/msom/hit_map", name="hit map"),
                *curves,
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) quaternions as rerun's (x, y, z, w)."""
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def _square_outline(box, loc, cell: float) -> np.ndarray:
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

    def take(self):
        out = (np.asarray(self.steps, dtype=np.int64), np.asarray(self.times), self.rows)
        self.rows, self.steps, self.times = [], [], []
        return out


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
        self.rec.send_property("versions", rr.AnyValues(**versions()))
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
        from haptics.physics import PhysicalHands

        self.world = world
        hands = getattr(world, "hands", None)
        if isinstance(hands, PhysicalHands):
            self.attach_hands(hands, world.box, world.landmarks[self.hand], motions)
        else:  # drawn at the nominal pose of its discrete state, by a hand that never moves
            self._motions = motions
            self.hands = PhysicalHands(world.box, [world.landmarks[self.hand].tolist()])
            self._static_scene(world.box, world.landmarks[self.hand])

    def attach_hands(self, hands, box, landmarks, motions: bool = True) -> None:
        """Record physical hands directly (``check-physics``): hand ``self.hand``'s motions."""
        self._physics, self._motions, self.hands = True, motions, hands
        if motions:
            hands.traced = self.hand
            hands.frames.clear()
        self._static_scene(box, landmarks)

    def _static_scene(self, box, landmarks) -> None:
        rec, cell = self.rec, self.hands.cell
        vertices, faces = self.hands.object_mesh(0)
        rec.log(
            "world/object",
            rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces, albedo_factor=(0.75, 0.75, 0.78, 0.6)),
            static=True,
        )
        if isinstance(box, PatchedMesh):
            self._patches(box, landmarks, cell)
        else:
            self._squares(box, landmarks, cell)
        halves = self.hands.pad_half_sizes
        rec.log(
            "world/hand/palm", rr.Boxes3D(half_sizes=[halves[0]], colors=(90, 90, 95), fill_mode="solid"), static=True
        )
        rec.log(
            "world/hand/finger",
            rr.Boxes3D(half_sizes=[halves[1]], colors=(140, 140, 150), fill_mode="solid"),
            static=True,
        )

    def _squares(self, box, landmarks, cell: float) -> None:
        rec = self.rec
        place = self.hands.placement
        outlines = [place.rot @ _square_outline(box, loc, cell).T for loc in box.locations]
        outlines = [(o + place.pos[:, None]).T for o in outlines]
        rec.log(
            "world/object/squares",
            rr.LineStrips3D(outlines, colors=[FACE_COLOURS[loc.face] for loc in box.locations], radii=0.0006),
            static=True,
        )
        if len(landmarks):
            centres, halves = [], []
            for j in landmarks:
                loc = box.locations[int(j)]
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
        centres = np.array([loc.centre for loc in box.locations], dtype=np.float64) * cell / 2
        self._centres = centres @ place.rot.T + place.pos
        self._face_of = [loc.face for loc in box.locations]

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
        from haptics.actions import ARTICULATED  # the physical hand's actions

        names = ARTICULATED.names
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
        """Send every buffered row."""
        rec = self.rec
        for name, buf in self._buffers.items():
            if not buf.rows:
                continue
            steps, times, rows = buf.take()
            index = self._index(steps, times)
            if name == "pose":
                pos = np.array([r[0] for r in rows])
                quat = _xyzw(np.array([r[1] for r in rows]))
                for j, part in enumerate(("palm", "finger")):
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
        keep = max(self.window, 1)
        if len(self._hits) > 4 * keep:  # only the last window is ever needed again
            self._hits, self._d = self._hits[-keep:], self._d[-keep:]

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


# -- reading back ----------------------------------------------------------------------------


def _index_of(batch, timelines: tuple[str, ...]) -> tuple[str, np.ndarray] | None:
    for name in timelines:
        if name in batch.schema.names:
            return name, batch.column(name).to_numpy(zero_copy_only=False).astype(np.int64)
    return None


_SCENE = {
    "/world/object": ("Mesh3D:vertex_positions", "Mesh3D:triangle_indices"),
    "/world/hand/palm": ("Boxes3D:half_sizes", "Transform3D:translation", "Transform3D:quaternion"),
    "/world/hand/finger": ("Boxes3D:half_sizes", "Transform3D:translation", "Transform3D:quaternion"),
    "/world/contacts": ("Points3D:positions",),
    "/world/contacts/forces": ("Arrows3D:origins", "Arrows3D:vectors"),
}


def _scene_rows(entity: str, batch, scene: dict, last_step: dict[str, int]) -> None:
    """Keep the static geometry and the last recorded row of the hand and contacts."""
    if entity not in _SCENE:
        return
    names = batch.schema.names
    steps = batch.column("step").to_numpy() if "step" in names else None
    for component in _SCENE[entity]:
        if component not in names:
            continue
        rows = batch.column(component).to_pylist()
        if steps is None:  # static
            scene[(entity, component)] = np.asarray(rows[-1], dtype=np.float64)
            continue
        k = int(np.argmax(steps))
        if int(steps[k]) >= last_step.get(entity + component, -1):
            last_step[entity + component] = int(steps[k])
            scene[(entity, component)] = np.asarray(rows[k], dtype=np.float64)


def read_recording(path: Path) -> dict:
    """What ``haptics plot`` draws, read back from a recording with rerun's own reader:
    ``series`` {entity: (timeline, index, values)}, the last ``hit_map`` and ``unit_location``,
    and the ``command`` that made it. Raises ``BadRecordingPath`` for a file it cannot read."""
    import rerun.chunk as rc

    path = Path(path)
    if not path.is_file():
        raise BadRecordingPath(f"{path}: no such recording")
    try:
        chunks = list(rc.RrdReader(str(path)).stream())
    except Exception as e:  # rerun raises its own error types for files it cannot decode
        raise BadRecordingPath(f"{path}: not a readable rerun recording ({e})") from e
    series: dict[str, list] = {}
    latest: dict[str, tuple[int, object]] = {}
    command = None
    scene: dict = {}
    last_step: dict[str, int] = {}
    for ch in chunks:
        batch = ch.to_record_batch()
        entity = ch.entity_path
        names = batch.schema.names
        _scene_rows(entity, batch, scene, last_step)
        if entity == "/__properties/run" and "command" in " ".join(names):
            column = next(n for n in names if n.endswith("command"))
            command = batch.column(column).to_pylist()[0]
            command = command[0] if isinstance(command, list) else command
        if "Scalars:scalars" in names:
            index = _index_of(batch, ("step", "epoch"))
            if index is not None:
                values = np.array([v[0] for v in batch.column("Scalars:scalars").to_pylist()], dtype=np.float64)
                series.setdefault(entity, []).append((index[0], index[1], values))
        for component in ("Tensor:data", "Image:buffer"):
            if component in names and entity in ("/msom/hit_map", "/msom/unit_location"):
                index = _index_of(batch, ("step",))
                rows = batch.column(component).to_pylist()
                for k, row in enumerate(rows):
                    step = int(index[1][k]) if index else -1
                    if entity not in latest or step >= latest[entity][0]:
                        latest[entity] = (step, row)
    out = {"command": command, "series": {}, "hit_map": None, "unit_location": None, "scene": scene}
    for entity, parts in series.items():
        timeline = parts[0][0]
        x = np.concatenate([p[1] for p in parts])
        y = np.concatenate([p[2] for p in parts])
        order = np.argsort(x, kind="stable")
        out["series"][entity.lstrip("/")] = (timeline, x[order], y[order])
    if "/msom/hit_map" in latest:
        tensor = latest["/msom/hit_map"][1][0]
        out["hit_map"] = np.asarray(tensor["buffer"], dtype=np.float64).reshape(tensor["shape"])
    if "/msom/unit_location" in latest:
        pixels = np.asarray(latest["/msom/unit_location"][1][0], dtype=np.uint8)
        side = math.isqrt(len(pixels) // 3)
        out["unit_location"] = pixels.reshape(side, side, 3)
    return out


def _rotation(xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _draw_scene(ax, scene: dict) -> None:
    """The object, the hand at its last recorded pose, and the last contacts with their forces."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    vertices = scene[("/world/object", "Mesh3D:vertex_positions")].reshape(-1, 3)
    faces = scene[("/world/object", "Mesh3D:triangle_indices")].reshape(-1, 3).astype(int)
    ax.add_collection3d(
        Poly3DCollection(vertices[faces], facecolor=(0.75, 0.75, 0.8, 0.35), edgecolor=(0.4, 0.4, 0.45, 0.3))
    )
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    quads = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    for part, colour in (("palm", (0.35, 0.35, 0.4, 0.9)), ("finger", (0.55, 0.55, 0.6, 0.9))):
        entity = f"/world/hand/{part}"
        if (entity, "Transform3D:translation") not in scene:
            continue
        half = scene[(entity, "Boxes3D:half_sizes")].reshape(-1, 3)[0]
        rot = _rotation(scene[(entity, "Transform3D:quaternion")].reshape(4))
        corners = (signs * half) @ rot.T + scene[(entity, "Transform3D:translation")].reshape(3)
        ax.add_collection3d(Poly3DCollection([corners[q] for q in quads], facecolor=colour, edgecolor="k", lw=0.3))
    if ("/world/contacts/forces", "Arrows3D:vectors") in scene:
        origins = scene[("/world/contacts/forces", "Arrows3D:origins")].reshape(-1, 3)
        vectors = scene[("/world/contacts/forces", "Arrows3D:vectors")].reshape(-1, 3)
        ax.scatter(*origins.T, color="red", s=8)
        ax.quiver(*origins.T, *(vectors * 5).T, color="red", lw=1)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, span = (lo + hi) / 2, (hi - lo).max() * 0.8
    ax.set(xlim=(centre[0] - span, centre[0] + span), ylim=(centre[1] - span, centre[1] + span))
    ax.set(zlim=(centre[2] - span, centre[2] + span), title="hand and object (last step)")
    ax.set_axis_off()


def plot_recording(path: Path, out: Path) -> Path:
    """A PNG summary of a recording for people without the viewer: the hit map, the
    unit-location map and the P_max / D_geodesic curves, or for ``reach`` the attempts and
    reward per epoch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    data = read_recording(path)
    series = data["series"]
    panels = []
    if ("/world/object", "Mesh3D:vertex_positions") in data["scene"]:
        panels.append("scene")
    if data["hit_map"] is not None:
        panels.append("hit_map")
    if data["unit_location"] is not None:
        panels.append("unit_location")
    panels += [name for name in ("p_max", "d_geodesic") if any(k.startswith(f"metrics/{name}/") for k in series)]
    panels += [name for name in ("attempts", "reward") if any(k.startswith(f"reach/{name}/") for k in series)]
    if not panels:
        raise BadRecordingPath(f"{path}: holds nothing to plot (no hit map, no curves)")
    fig = plt.figure(figsize=(4.6 * len(panels), 4.0))
    for i, panel in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d" if panel == "scene" else None)
        if panel == "scene":
            _draw_scene(ax, data["scene"])
        elif panel == "hit_map":
            im = ax.imshow(data["hit_map"], aspect="auto", interpolation="nearest", cmap="viridis")
            ax.set(title="hit map", xlabel="location", ylabel="MSOM unit")
            fig.colorbar(im, ax=ax, label="hits")
        elif panel == "unit_location":
            ax.imshow(data["unit_location"], interpolation="nearest")
            ax.set(title="each unit's most probable location", xticks=[], yticks=[])
            handles = [Patch(color=np.array(c) / 255, label=f) for f, c in FACE_COLOURS.items()]
            handles.append(Patch(color="black", label="no hits"))
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, title="face")
        else:
            group = "metrics" if panel in ("p_max", "d_geodesic") else "reach"
            for key, (timeline, x, y) in sorted(series.items()):
                if key.startswith(f"{group}/{panel}/"):
                    who = key.rsplit("/", 1)[1]
                    hand = series.get(f"{group}/{panel}/hand")
                    if who == "mean" and hand is not None and np.array_equal(hand[2], y):
                        continue  # one seed: the mean is the hand's own curve
                    style = "--" if who in ("chance", "optimum") else "-"
                    ax.plot(x, y, style, lw=1.2, label=who)
                    ax.set_xlabel(timeline)
            titles = {
                "p_max": "P_max (sliding window)",
                "d_geodesic": "D_geodesic (sliding window)",
                "attempts": "attempts per epoch (median over seeds)",
                "reward": "reward per epoch (median over seeds)",
            }
            ax.set_title(titles[panel])
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{Path(path).name}" + (f" (haptics {data['command']})" if data["command"] else ""))
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
