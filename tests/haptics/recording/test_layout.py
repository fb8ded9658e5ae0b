"""The layouts recordings open on (no pixels: the blueprint's views, what they show, the
cameras), held against what each command's recording holds."""

import collections

import numpy as np
import pytest
import rerun.chunk as rc
from scipy.spatial.transform import Rotation

from haptics.recording.layout import DISTANCE, LAYOUTS, Scene, application_id, blueprint
from haptics.recording.recorder import SERIES_COLOURS
from haptics.recording.scene import EYE_DISTANCE
from studies.cli import main

pytestmark = [pytest.mark.mujoco, pytest.mark.xdist_group("recording-layouts")]  # one set of recordings

SIDE = 10  # the paper's MSOM: 10 x 10 units


def views(container):
    for item in container.contents:
        if hasattr(item, "origin"):
            yield item
        else:
            yield from views(item)


def shows(view, entity: str) -> bool:
    """Whether ``view`` shows ``entity`` by its origin and content rules (rerun's ``+``/``-``, ``/**``)."""
    rules = view.contents if isinstance(view.contents, list) else [view.contents]
    origin = str(view.origin)
    shown = False
    for rule in rules:
        rule = str(rule).replace("$origin", origin).strip()
        sign, path = (rule[0], rule[1:].strip()) if rule[0] in "+-" else ("+", rule)
        hit = entity == path[:-3] or entity.startswith(path[:-2]) if path.endswith("/**") else entity == path
        if hit:
            shown = sign == "+"
    return shown


def contents(path):
    """Per entity: temporal rows, and whether it has static data; and the file's application id."""
    rows, static = collections.Counter(), set()
    reader = rc.RrdReader(str(path))
    for ch in reader.stream():
        if ch.entity_path.startswith("/__properties"):
            continue
        if ch.is_static:
            static.add(ch.entity_path)
        else:
            rows[ch.entity_path] += ch.num_rows
    return rows, static, reader.recordings()[0].application_id


RUNS = {
    "explore": ["explore", "--world", "mujoco", "--landmarks", "4", "--steps", "40", "--heldout-steps", "10", "--seeds",
                "2"],
    "explore-curved": ["explore", "--world", "mujoco", "--steps", "20", "--heldout-steps", "0"],
    "reach": ["reach", "--seeds", "2", "--epochs", "4", "--representation-epochs", "2"],
    "check-physics": ["check-physics", "--object", "1x1x1", "--walk", "10"],
    "identify": ["identify", "--objects", "cube", "cuboid", "--trials", "1", "--policy", "random", "--world",
                 "reference", "--trial-world", "mujoco", "--explore-steps", "60", "--calibration-steps", "200",
                 "--no-cache", "--workers", "1"],
}  # fmt: skip


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    import trimesh

    root = tmp_path_factory.mktemp("layouts")
    ball = root / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=0.1).export(ball)
    made = {}
    for layout, args in RUNS.items():
        args = [*args, "--object", str(ball)] if layout == "explore-curved" else args
        out = ["--out", str(root / layout)] if layout == "reach" else []
        path = root / f"{layout}.rrd"
        assert main([*args, *out, "--quiet", "--record", str(path)]) == 0, layout
        made[layout] = path
    return made


@pytest.mark.parametrize("layout", LAYOUTS)
def test_each_command_opens_on_its_own_layout_with_no_empty_view(recordings, layout):
    rows, static, app = contents(recordings[layout])
    assert app == application_id(layout)  # the viewer keeps a layout per application id
    motions = layout != "reach"
    shown = list(views(blueprint(layout, Scene((0, 0, 0), 0.1, 24, motions), SIDE).root_container))
    for view in shown:  # every view shows something of this recording
        data = [e for e in rows if shows(view, e)]
        geometry = [e for e in static if shows(view, e)] if view.class_identifier == "3D" else []
        assert data or geometry, f"{layout}: the view {view.name!r} would be empty"
    for entity in set(rows) | static:  # every recorded channel is in some view
        assert any(shows(view, entity) for view in shown), f"{layout}: {entity} is in no view"
    names = {str(v.name) for v in shown}
    assert ("hand, close" in names) == motions and "object" in names


def test_no_two_layouts_share_an_application_id(recordings):
    apps = {contents(path)[2] for path in recordings.values()}
    assert len(apps) == len(LAYOUTS)


def test_the_overview_frames_the_object_from_its_size():
    centre, size = np.array([0.05, 0.05, 0.05]), 0.1
    bp = blueprint("explore", Scene(tuple(centre), size, 24), SIDE)
    overview = next(v for v in views(bp.root_container) if v.name == "object")
    eye = overview.properties["EyeControls3D"]
    position = np.asarray(eye.position.as_arrow_array().to_pylist()[0])
    target = np.asarray(eye.look_target.as_arrow_array().to_pylist()[0])
    np.testing.assert_allclose(target, centre, atol=1e-6)
    assert np.linalg.norm(position - centre) == pytest.approx(DISTANCE * size, rel=1e-5)
    assert position[2] > centre[2] + size / 2  # from above the object: its top face in sight


def _temporal(path, entity, component):
    out = []
    for ch in rc.RrdReader(str(path)).stream():
        if ch.entity_path == entity and not ch.is_static:
            out += ch.to_record_batch().column(component).to_pylist()
    return np.array(out, dtype=np.float64).reshape(len(out), -1)


def test_the_close_camera_looks_at_the_palm_from_outside_the_object(recordings):
    path = recordings["explore"]
    palm = _temporal(path, "/world/hand/palm", "Transform3D:translation")
    eye = _temporal(path, "/world/eye", "Transform3D:translation")
    look = _temporal(path, "/world/eye", "Transform3D:quaternion")
    assert len(palm) == len(eye) > 100
    offset = palm - eye
    away = EYE_DISTANCE * np.linalg.norm([0.8, 0.45, 0.3])  # outwards, aside and above the palm
    np.testing.assert_allclose(np.linalg.norm(offset, axis=1), away, rtol=1e-4)
    forward = Rotation.from_quat(look).apply([0.0, 0.0, 1.0])  # a camera looks along its +z
    np.testing.assert_allclose(forward, offset / np.linalg.norm(offset, axis=1, keepdims=True), atol=1e-5)
    # the cube spans [0, 0.1] on each axis: the camera is never inside it, nor nearer its centre than the palm
    inside = np.all((eye > -0.001) & (eye < 0.101), axis=1)
    assert not inside.any()
    centre = np.full(3, 0.05)
    assert (np.linalg.norm(eye - centre, axis=1) > np.linalg.norm(palm - centre, axis=1)).all()


def test_the_hit_map_is_an_image_with_its_range_and_named_rows(recordings):
    path = recordings["explore"]
    fmt = depth = None
    for ch in rc.RrdReader(str(path)).stream():
        if ch.entity_path == "/msom/hit_map" and not ch.is_static:  # (its static part: the rows' stretch)
            batch = ch.to_record_batch()
            fmt = batch.column("DepthImage:format").to_pylist()[-1]
            depth = batch.column("DepthImage:depth_range").to_pylist()[-1]
            assert "sim_time" in batch.schema.names  # on the physics' own timeline too
        if ch.entity_path == "/msom/hit_map/locations":
            labels = ch.to_record_batch().column("Points2D:labels").to_pylist()[-1]
    fmt = fmt[0] if isinstance(fmt, list) else fmt
    assert (fmt["height"], fmt["width"]) == (24, SIDE * SIDE)  # a row per location, a column per unit
    from haptics.recording.readback import read_recording

    hits = read_recording(path)["hit_map"]
    assert np.asarray(depth).ravel().tolist() == [0.0, hits.max()]
    assert labels == ["+x", "-x", "+y", "-y", "+z", "-z"]


def test_a_name_has_one_colour_in_every_panel_and_a_panel_no_two_alike(recordings):
    colours: dict[str, set] = collections.defaultdict(set)
    panels: dict[str, list] = collections.defaultdict(list)
    for path in recordings.values():
        for ch in rc.RrdReader(str(path)).stream():
            if ch.is_static and "SeriesLines:colors" in ch.to_record_batch().schema.names:
                batch = ch.to_record_batch()
                name = batch.column("SeriesLines:names").to_pylist()[-1][0]
                colour = tuple(np.atleast_1d(batch.column("SeriesLines:colors").to_pylist()[-1]).tolist())
                colours[name].add(colour)
                panels[(path.stem, ch.entity_path.rsplit("/", 1)[0])].append(colour)
    assert {"hand", "hand, held-out", "chance", "mean", "palm_yaw", "cube", "cuboid"} <= set(colours)
    assert all(len(c) == 1 for c in colours.values()), colours
    for panel, drawn in panels.items():
        assert len(set(drawn)) == len(drawn), panel
    assert {n: c.pop() for n, c in colours.items() if n in SERIES_COLOURS} == {
        n: tuple(int(x) for x in np.atleast_1d(_packed(SERIES_COLOURS[n]))) for n in colours if n in SERIES_COLOURS
    }


def _packed(rgb) -> int:
    """rerun's colour as stored: 0xRRGGBBAA."""
    r, g, b = rgb
    return (r << 24) | (g << 16) | (b << 8) | 255
