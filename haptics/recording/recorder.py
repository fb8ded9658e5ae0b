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
    world/object/faces              the faces' names, in their colours (static)
    world/eye                       the close view's camera, posed outside the palm at every pose
    world/location(/outline)        the ground-truth square under the hand: centre, outline
    slip/events                     a text log line per attempt: action, outcome, slip event
    slip/<channel>                  what the slip discretiser integrated, per executed action
                                    (``SLIP_CHANNELS``: pad travel in cells, turns in radians)
    input/x                         the input vector x(t), one pixel per component (white: 1)
    msom/activity, msom/winner      the MSOM pattern as a side x side image, the winning unit (a ring)
    msom/hit_map(/locations)        hits per (location, unit) as an image with its range, the rows'
                                    names; at the first step, every ``snapshot_every`` steps, the end
    msom/unit_location(/legend)     each unit's most probable location, coloured by face; the legend
    metrics/p_max/*, metrics/d_geodesic/*
                                    sliding-window means (recorded hand, mean over seeds, chance;
                                    ``*_heldout`` in the held-out phase)
    identify/belief/<object>, identify/tries
                                    the recorded trial's belief after each try, and the tries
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
from haptics.objects.patches import PatchedMesh
from haptics.physics.hands import PhysicalHands
from haptics.recording.layout import Scene, application_id, blueprint, hit_map_stretch, layout_for
from haptics.recording.scene import (
    CONTACT,
    FACE_COLOURS,
    PADS,
    TRUE_LOCATION,
    Drawn,
    draw_world,
    eye_poses,
    object_scene,
    xyzw,
)
from haptics.rules.actions import ARTICULATED
from haptics.versions import versions

NO_HITS = (0, 0, 0)
SLIP_CHANNELS = ("palm_forward", "palm_left", "palm_yaw", "finger_forward", "finger_left", "hinge")
"""What the slip discretiser integrates over a motion: pad travel in cells, turns in radians."""
SERIES_COLOURS = {
    "hand": (230, 159, 0),
    "mean": (86, 180, 233),
    "chance": (160, 160, 160),
    "hand, held-out": (204, 121, 167),
    "mean, held-out": (0, 114, 178),
    "model": (86, 180, 233),
    "baseline": (213, 94, 0),
    "optimum": (160, 160, 160),
    "palm_forward": (230, 159, 0),
    "palm_left": (86, 180, 233),
    "palm_yaw": (0, 158, 115),
    "finger_forward": (240, 228, 66),
    "finger_left": (204, 121, 167),
    "hinge": (213, 94, 0),
    "agrees": (0, 158, 115),
}
"""One colour per curve name, the same in every panel (Okabe and Ito's colour-blind-safe set)."""
OBJECT_COLOURS = (
    (230, 159, 0), (86, 180, 233), (0, 158, 115), (240, 228, 66), (0, 114, 178), (213, 94, 0),
    (204, 121, 167), (255, 255, 255), (150, 75, 0), (160, 160, 160), (120, 60, 200), (255, 120, 120),
)  # fmt: skip
"""Colours of the objects' belief curves, in the order of the objects (then again, dashed)."""
GREY = (220, 220, 220)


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
        self.properties = properties
        self.rec = None  # opened with its layout once the object is known (``_open``)
        self.layout = None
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
        self._side: int | None = None  # the learner's side x side units, from its first step
        self._seeds = 1
        self._stretched = False  # the hit map's row stretch logged

    def _open(self, scene: Scene, curved: bool = False) -> None:
        """Start the file on the layout of this command for an object ``scene`` (its own
        application id: the viewer keeps a layout per application, so that no recording opens on
        another's)."""
        if self.rec is not None:
            return
        self.layout = layout_for(self.command, curved)
        self.rec = rr.RecordingStream(application_id(self.layout), recording_id=str(uuid.uuid4()), send_properties=True)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec.save(str(self.path), default_blueprint=blueprint(self.layout, scene))  # a new file: never mixed
        self.rec.send_recording_name(f"haptics {self.command}")
        props = self.properties
        flat = {k: (v if isinstance(v, int | float | str | bool) else json.dumps(v)) for k, v in props.items()}
        self.rec.send_property("run", rr.AnyValues(command=self.command, **flat))
        self.rec.send_property("versions", rr.AnyValues(**{k: v or "not installed" for k, v in versions().items()}))
        self._styled: set[str] = set()

    def _style(self, path: str) -> None:
        """The curve at ``path`` drawn in its name's colour (``SERIES_COLOURS``), once."""
        if path in self._styled:
            return
        self._styled.add(path)
        name = path.rsplit("/", 1)[1].replace("_heldout", ", held-out")
        if name in SERIES_COLOURS:
            self.rec.log(path, rr.SeriesLines(colors=[SERIES_COLOURS[name]], names=[name], widths=[1.5]), static=True)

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
        scene, vertices, faces = object_scene(self.hands, obj, self._physics and self._motions)
        self._open(scene, isinstance(obj, PatchedMesh))
        self._drawn: Drawn = draw_world(self.rec, self.hands, obj, landmarks, scene, vertices, faces, self._motions)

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
        self._buffer("winner").add(t, time, int(view.winner[b]))
        if self._side is None:  # the first step: the learner's size is known now
            self._side = math.isqrt(view.pattern.shape[1])
            self._seeds = len(view.hit)
            self._legends(self._side)
            self.rec.send_blueprint(blueprint(self.layout, self._drawn.scene, self._side))  # framed for this learner
        self._buffer("location").add(t, time, int(view.location[b]))
        self._hits.append(np.array([view.hit[b], view.hit.mean()]))
        self._d.append(np.array([view.d_geodesic[b], view.d_geodesic.mean()]))
        self._buffer("scores").add(t, time, view.phase)
        self._steps_done += 1
        if t == 0 or (t + 1) % self.snapshot_every == 0:
            self.snapshot(view.hit_map.counts[b], t)
        if self._steps_done % self.flush_every == 0:
            self.flush()

    def identify_objects(self, names) -> None:
        """The objects of an identification, in the order of the beliefs to come: each its own
        colour (dashed past the palette's end)."""
        self._objects = [str(n) for n in names]
        for k, obj in enumerate(self._objects):
            colour = OBJECT_COLOURS[k % len(OBJECT_COLOURS)]
            style = rr.SeriesLines(colors=[colour], names=[obj], widths=[2.0 if k < len(OBJECT_COLOURS) else 1.0])
            self.rec.log(f"identify/belief/{obj}", style, static=True)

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
        """The hit map ``[units, locations]`` and the unit-location map, at ``step`` (and at the
        simulated time, on physics): images with their colour scale and the locations named."""
        rec = self.rec
        rec.set_time("step", sequence=step)
        if self._physics:
            rec.set_time("sim_time", duration=self.sim_time)
        hits = np.ascontiguousarray(counts.T, dtype=np.float32)  # a row per location, a column per unit
        top = max(float(hits.max()), 1.0)
        rec.log("msom/hit_map", rr.DepthImage(hits, meter=1.0, colormap="viridis", depth_range=[0.0, top]))
        if not self._stretched:  # rows drawn taller: readable for any learner's units
            rec.log("msom/hit_map", rr.Transform3D(scale=[1.0, hit_map_stretch(*hits.shape), 1.0]), static=True)
            self._stretched = True
        rows, names = self._drawn.row_names
        rec.log(
            "msom/hit_map/locations",
            rr.Points2D([[-0.5, k + 0.5] for k in rows], radii=0.01, labels=names, show_labels=True, colors=GREY),
        )
        side = math.isqrt(counts.shape[0])
        colours = np.array(
            [FACE_COLOURS[self._drawn.face_of[int(np.argmax(row))]] if row.sum() else NO_HITS for row in counts],
            dtype=np.uint8,
        ).reshape(side, side, 3)
        rec.log("msom/unit_location", rr.Image(colours))
        rec.reset_time()

    def _legends(self, side: int) -> None:
        """What the colours of the unit-location map mean, in a column beside it."""
        faces = [*FACE_COLOURS, "none"]
        self.rec.log(
            "msom/unit_location/legend",
            rr.Points2D(
                [[side + 1.2, side * (k + 0.5) / len(faces)] for k in range(len(faces))],
                radii=0.35,
                colors=[*FACE_COLOURS.values(), (60, 60, 60)],
                labels=faces,
                show_labels=True,
            ),
            static=True,
        )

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
            self._style(path)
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
            wxyz = np.array([r[1] for r in rows])
            quat = xyzw(wxyz)
            for j, part in enumerate(PADS[: pos.shape[1]]):
                cols = rr.Transform3D.columns(translation=pos[:, j], quaternion=quat[:, j])
                rec.send_columns(f"world/hand/{part}", indexes=index, columns=cols)
            eye, look = eye_poses(pos[:, 0], quat[:, 0], self._drawn.palm_axis, self._drawn.scene.centre)
            cols = rr.Transform3D.columns(translation=eye, quaternion=look)
            rec.send_columns("world/eye", indexes=index, columns=cols)
        elif name == "events":
            rec.send_columns("slip/events", indexes=index, columns=rr.TextLog.columns(text=rows))
        elif name == "slip":
            values = np.array(rows)
            for j, channel in enumerate(SLIP_CHANNELS):
                self._style(f"slip/{channel}")
                rec.send_columns(f"slip/{channel}", indexes=index, columns=rr.Scalars.columns(scalars=values[:, j]))
        elif name == "contacts":
            lengths = [len(r[0]) for r in rows]
            points = np.concatenate([r[0] for r in rows]).reshape(-1, 3)
            forces = np.concatenate([r[1] for r in rows]).reshape(-1, 3)
            colours = np.tile(np.array(CONTACT, dtype=np.uint8), (len(points), 1))
            radii = np.full(len(points), 0.004, dtype=np.float32)
            rec.send_columns(
                "world/contacts",
                indexes=index,
                columns=rr.Points3D.columns(positions=points, colors=colours, radii=radii).partition(lengths),
            )
            cols = rr.Arrows3D.columns(origins=points, vectors=forces * 0.1, colors=colours, radii=radii * 0.4)
            rec.send_columns("world/contacts/forces", indexes=index, columns=cols.partition(lengths))
        elif name == "x":
            values = (np.stack(rows) > 0.5).astype(np.uint8) * 255  # x(t) is 0/1: one pixel a component
            fmt = rr.components.ImageFormat(width=values.shape[1], height=1, color_model="L", channel_datatype="U8")
            cols = rr.Image.columns(buffer=[v.tobytes() for v in values], format=[fmt] * len(rows))
            rec.send_columns("input/x", indexes=index, columns=cols)
        elif name == "activity":
            values = np.stack(rows)
            side = math.isqrt(values.shape[1])
            fmt = rr.components.ImageFormat(width=side, height=side, channel_datatype="F32")
            ranges = np.stack([values.min(axis=1), np.maximum(values.max(axis=1), values.min(axis=1) + 1e-6)], axis=1)
            cols = rr.DepthImage.columns(
                buffer=[v.tobytes() for v in values],
                format=[fmt] * len(rows),
                colormap=["viridis"] * len(rows),
                depth_range=ranges,
            )
            rec.send_columns("msom/activity", indexes=index, columns=cols)
        elif name == "winner":  # a ring on the activity image, at the winning unit
            side = self._side
            w = np.array(rows, dtype=np.int64)
            at = np.stack([w % side + 0.5, w // side + 0.5], axis=1)
            ring = np.tile(np.array([255, 60, 60], dtype=np.uint8), (len(w), 1))
            cols = rr.Points2D.columns(positions=at, radii=np.full(len(w), 0.45), colors=ring)
            rec.send_columns("msom/winner", indexes=index, columns=cols)
        elif name == "location":  # the true square: its centre and its outline, over the surface
            where = np.array(rows, dtype=np.int64)
            cols = rr.Points3D.columns(
                positions=self._drawn.centres[where],
                colors=np.tile(np.array(TRUE_LOCATION, dtype=np.uint8), (len(where), 1)),
                radii=np.full(len(where), 0.003, dtype=np.float32),
            )
            rec.send_columns("world/location", indexes=index, columns=cols)
            strips = [strip for k in where for strip in self._drawn.outlines[k]]
            lengths = [len(self._drawn.outlines[k]) for k in where]
            cols = rr.LineStrips3D.columns(
                strips=strips,
                colors=np.tile(np.array(TRUE_LOCATION, dtype=np.uint8), (len(strips), 1)),
                radii=np.full(len(strips), 0.0015, dtype=np.float32),
            )
            rec.send_columns("world/location/outline", indexes=index, columns=cols.partition(lengths))
        elif name == "check":
            rec.send_columns("check/log", indexes=index, columns=rr.TextLog.columns(text=[r[0] for r in rows]))
            agree = np.array([float(r[1]) for r in rows])
            self._style("check/agrees")
            rec.send_columns("check/agrees", indexes=index, columns=rr.Scalars.columns(scalars=agree))
        elif name == "scores":
            self._send_scores(steps, times, rows)
        elif name == "belief":
            values = np.stack(rows)
            for j, obj in enumerate(self._objects):
                cols = rr.Scalars.columns(scalars=values[:, j])
                rec.send_columns(f"identify/belief/{obj}", indexes=index, columns=cols)
        elif name == "tries":
            rec.send_columns("identify/tries", indexes=index, columns=rr.TextLog.columns(text=rows))

    def _send_scores(self, steps: np.ndarray, times: np.ndarray, phases: list) -> None:
        """Sliding-window means of P_max and D_geodesic over the last ``window`` steps: the held-out
        phase's under names of their own (``hand, held-out``), so that where it starts shows; the
        mean over seeds only where there are several."""
        hits, d = np.array(self._hits), np.array(self._d)
        first = len(hits) - len(steps)
        held = np.array([p == "held-out" for p in phases])
        whos = ("hand", "mean") if self._seeds > 1 else ("hand",)
        for name, values in (("p_max", hits), ("d_geodesic", d)):
            cum = np.vstack([np.zeros((1, 2)), np.cumsum(values, axis=0)])
            ends = np.arange(first + 1, len(values) + 1)
            starts = np.maximum(0, ends - self.window)
            means = (cum[ends] - cum[starts]) / (ends - starts)[:, None]
            for phase, rows in (("", ~held), ("_heldout", held)):
                if not rows.any():
                    continue
                sub = self._index(steps[rows], times[rows])
                for j, who in enumerate(whos):
                    self._style(f"metrics/{name}/{who}{phase}")
                    cols = rr.Scalars.columns(scalars=means[rows, j])
                    self.rec.send_columns(f"metrics/{name}/{who}{phase}", indexes=sub, columns=cols)
            chance = getattr(self, "_chance", None)
            if chance is not None:
                level = np.full(len(steps), chance[0] if name == "p_max" else chance[1])
                cols = rr.Scalars.columns(scalars=level)
                self._style(f"metrics/{name}/chance")
                self.rec.send_columns(f"metrics/{name}/chance", indexes=self._index(steps, times), columns=cols)

    def close(self) -> None:
        """Send what is buffered and close the file (its footer written: ``rerun rrd verify`` passes)."""
        if self._closed:
            return
        self._closed = True
        if self.rec is None:  # stopped before the object was known: the file holds the run's facts
            self._open(Scene((0.0, 0.0, 0.0), 0.2))
        try:
            self.flush()
        finally:
            self.rec.flush()
            self.rec.disconnect()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
