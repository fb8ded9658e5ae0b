"""The repair pipeline, one small generated mesh per defect real files have, each checked
against an answer worked out independently (hand-computed volumes and sizes, the file itself)."""

import json

import numpy as np
import pytest
import trimesh

from haptics.objects import Box, PatchedMesh
from haptics.objects.mesh import BadMesh, read_mesh
from haptics.objects.repair import FACE_BUDGET, MAX_DEVIATION, face_budget

CELL = 0.05


def sphere(radius=0.1, subdivisions=3, centre=(0.0, 0.0, 0.0)):
    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    s.apply_translation(centre)
    return s


def names(read):
    return [s.name for s in read.steps]


def seamed_cube_obj(path, size=0.1):
    """A textured OBJ cube as exporters write it: each face has its own four corners (their
    texture coordinates differ), so no edge is shared until positions are welded."""
    lines, k = [], 0
    h = size / 2
    for axis in range(3):
        for sign in (1, -1):
            u, v = [a for a in range(3) if a != axis]
            corners = []
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[v] = sign * h, du * h, dv * h
                corners.append(p)
            normal = np.zeros(3)
            normal[axis] = sign
            if np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), normal) < 0:
                corners = corners[::-1]
            for p in corners:
                lines.append(f"v {p[0]} {p[1]} {p[2]}")
            lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
            a = k + 1
            lines.append(f"f {a}/{a} {a + 1}/{a + 1} {a + 2}/{a + 2}")
            lines.append(f"f {a}/{a} {a + 2}/{a + 2} {a + 3}/{a + 3}")
            k += 4
    path.write_text("\n".join(lines) + "\n")
    return path


def test_texture_seams_are_welded_losslessly(tmp_path):
    path = seamed_cube_obj(tmp_path / "seams.obj")
    assert not trimesh.load(path, process=False).is_watertight  # as the file is
    read = read_mesh(path, repair="none")  # welding is lossless: even --repair none does it
    assert isinstance(read.obj, Box) and read.obj.size == (2, 2, 2)
    assert names(read) == ["merge vertices"] and read.deviation == 0.0
    assert read.watertight == "yes"


def test_degenerate_and_duplicate_faces_are_dropped(tmp_path):
    s = sphere()
    v = np.vstack([s.vertices, s.vertices[:1]])
    f = np.vstack([s.faces, [[0, 1, len(s.vertices)]], s.faces[:3]])  # a zero-area face, three doubled
    path = tmp_path / "brick.ply"
    trimesh.Trimesh(v, f, process=False).export(path)
    read = read_mesh(path, repair="none")
    step = read.steps[names(read).index("drop faces")]
    assert "1 degenerate and 3 duplicate" in step.detail
    assert len(read.mesh.faces) == len(s.faces) and read.mesh.is_watertight


def test_inside_out_winding_is_turned_outwards(tmp_path):
    s = sphere()
    path = tmp_path / "inside_out.stl"
    trimesh.Trimesh(s.vertices, s.faces[:, ::-1], process=False).export(path)
    read = read_mesh(path, repair="none")
    assert "fix winding" in names(read) and read.mesh.volume > 0
    assert read.mesh.volume == pytest.approx(s.volume)


def test_overlapping_closed_parts_become_one_solid_of_the_union_volume(tmp_path):
    r, d = 0.1, 0.1  # two spheres of radius r, centres d apart
    a, b = sphere(r, 4), sphere(r, 4, (d, 0.0, 0.0))
    path = tmp_path / "snowman.stl"
    trimesh.util.concatenate([a, b]).export(path)
    read = read_mesh(path)
    assert "union parts" in names(read) and read.pieces == 1
    lens = np.pi * (4 * r + d) * (2 * r - d) ** 2 / 12  # the overlap of two balls, by hand
    exact = 2 * (4 / 3) * np.pi * r**3 - lens
    assert read.mesh.volume == pytest.approx(exact, rel=0.02)
    assert isinstance(read.obj, PatchedMesh)


def test_overlapping_boxes_union_to_the_box_they_cover(tmp_path):
    a = trimesh.creation.box(extents=(2 * CELL, 2 * CELL, 2 * CELL))
    b = a.copy()
    b.apply_translation((CELL, 0.0, 0.0))  # overlaps a by one cell: together a 3 x 2 x 2 box
    path = tmp_path / "two_boxes.stl"
    trimesh.util.concatenate([a, b]).export(path)
    read = read_mesh(path)
    assert isinstance(read.obj, Box) and read.obj.size == (3, 2, 2)
    with pytest.raises(BadMesh, match="--repair none does not join"):
        read_mesh(path, repair="none")


def test_parts_that_touch_within_a_millimetre_are_one_object(tmp_path):
    a = trimesh.creation.box(extents=(2 * CELL, 2 * CELL, 2 * CELL))
    b = a.copy()
    b.apply_translation((2 * CELL + 0.0003, 0.0, 0.0))  # a 0.3 mm gap, as convex-part files have
    path = tmp_path / "parts.stl"
    trimesh.util.concatenate([a, b]).export(path)
    read = read_mesh(path)
    assert read.pieces == 1 and "union parts" in names(read)
    assert read.obj.size[0] == pytest.approx(4.0, abs=0.1)


def test_separate_objects_are_refused_with_their_count_or_one_is_chosen(tmp_path):
    big, small = sphere(0.1), sphere(0.06, 3, (0.5, 0.0, 0.0))
    path = tmp_path / "two.stl"
    trimesh.util.concatenate([small, big]).export(path)
    with pytest.raises(BadMesh, match=r"2 separate objects.*--piece"):
        read_mesh(path)
    first = read_mesh(path, piece=1)
    second = read_mesh(path, piece=2)
    assert first.mesh.volume == pytest.approx(big.volume, rel=1e-6)
    assert second.mesh.volume == pytest.approx(small.volume, rel=1e-6)
    assert first.pieces == 2 and "choose piece" in names(first)
    with pytest.raises(BadMesh, match="--piece 3: the file holds 2"):
        read_mesh(path, piece=3)


def test_a_small_hole_is_filled_close_to_the_file(tmp_path):
    s = sphere()
    path = tmp_path / "holed.stl"
    trimesh.Trimesh(s.vertices, s.faces[1:], process=False).export(path)
    read = read_mesh(path, repair="safe")
    assert names(read)[-1] == "fill holes" and read.watertight == "repaired"
    # The filled triangle's middle lies its inradius from the hole's rim, the nearest of the file.
    a, b, c = (s.vertices[i] / CELL for i in s.faces[0])
    sides = [np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)]
    inradius = 2 * s.area_faces[0] / CELL**2 / sum(sides)
    assert read.deviation == pytest.approx(inradius, rel=0.05) and read.mesh.is_watertight
    with pytest.raises(BadMesh, match="not watertight"):
        read_mesh(path, repair="none")


def open_cup(radius=0.05, height=0.1):
    """A single-walled cup: a cylinder's side and bottom, no top and no thickness."""
    c = trimesh.creation.cylinder(radius=radius, height=height, sections=48)
    top = c.triangles_center[:, 2] > height / 2 - 1e-9
    return trimesh.Trimesh(c.vertices, c.faces[~top], process=True)


def test_a_single_walled_cup_is_remeshed_watertight_or_refused_with_its_deviation(tmp_path):
    path = tmp_path / "mug.stl"
    cup = open_cup()
    cup.export(path)
    # Filling the cup's mouth would put a lid a radius (1 cell) from any wall: refused.
    with pytest.raises(BadMesh, match=r"not watertight .*cells") as err:
        read_mesh(path, repair="safe")
    assert "--repair full" in str(err.value)
    read = read_mesh(path)  # the default: full
    assert names(read)[-1] == "remesh" or "remesh" in names(read)
    assert read.mesh.is_watertight and 0 < read.deviation <= MAX_DEVIATION
    # the remeshed cup is still a cup: hollow (its volume is the wall's, far below the cylinder's)
    assert read.mesh.volume < 0.3 * np.pi * 0.05**2 * 0.1
    assert read.obj.size == pytest.approx((2.0, 2.0, 2.0), abs=0.2)


def test_an_open_box_with_a_missing_face_is_not_silently_closed(tmp_path):
    box = trimesh.creation.box(extents=(2 * CELL, 2 * CELL, 2 * CELL))
    top = box.face_normals[:, 2] > 0.5
    path = tmp_path / "open_box.stl"
    trimesh.Trimesh(box.vertices, box.faces[~top], process=False).export(path)
    with pytest.raises(BadMesh, match="cells"):
        read_mesh(path, repair="safe")  # a lid across a 2-cell mouth lies 1 cell from the walls
    read = read_mesh(path)
    assert "remesh" in names(read) and isinstance(read.obj, PatchedMesh)


def test_a_detailed_mesh_is_decimated_to_its_budget_within_the_bound(tmp_path):
    s = sphere(0.1, subdivisions=6)  # 81 920 faces on 50 square cells of surface
    path = tmp_path / "detailed.ply"
    s.export(path)
    budget = face_budget(float(s.area) / CELL**2)
    assert FACE_BUDGET[0] <= budget < len(s.faces)
    read = read_mesh(path)
    assert names(read) == ["decimate"] and len(read.mesh.faces) <= budget
    assert read.deviation < 0.05 and read.mesh.volume == pytest.approx(s.volume, rel=0.01)
    with pytest.raises(BadMesh, match="--repair none does not decimate"):
        read_mesh(path, repair="none")


def test_a_scene_of_several_nodes_has_its_transforms_applied(tmp_path):
    scene = trimesh.Scene()
    box = trimesh.creation.box(extents=(2 * CELL, 2 * CELL, 2 * CELL))
    scene.add_geometry(box, node_name="a", transform=trimesh.transformations.translation_matrix((0, 0, 0)))
    scene.add_geometry(box, node_name="b", transform=trimesh.transformations.translation_matrix((2 * CELL, 0, 0)))
    path = tmp_path / "scene.glb"
    scene.export(path)
    read = read_mesh(path)
    assert read.source == "scene of 2 mesh nodes"
    assert isinstance(read.obj, Box) and read.obj.size == (4, 2, 2)


@pytest.mark.parametrize("fmt", ["stl", "stl_ascii", "ply", "off", "obj", "glb"])
def test_every_format_reads_the_same_object(tmp_path, fmt):
    s = sphere(0.1, subdivisions=2)
    path = tmp_path / f"s.{fmt.split('_')[0]}"
    path.write_bytes(s.export(file_type=fmt) if isinstance(s.export(file_type=fmt), bytes) else b"")
    if path.stat().st_size == 0:
        path.write_text(s.export(file_type=fmt))
    read = read_mesh(path)
    assert read.obj.size == pytest.approx((4.0, 4.0, 4.0), abs=0.05)  # 20 cm in 5 cm cells
    assert read.scale_from == "metres"


def test_units_metres_when_plausible_else_fitted_or_as_told(tmp_path):
    path = tmp_path / "mm.stl"
    s = sphere(100.0)  # 200 units across: not a plausible size in metres
    s.export(path)
    fitted = read_mesh(path)
    assert fitted.scale_from == "fitted" and max(fitted.obj.size) == pytest.approx(4.0)
    told = read_mesh(path, units="mm")
    assert told.scale_from == "--units mm" and told.obj.size == pytest.approx((4.0, 4.0, 4.0), abs=0.05)


MJCF = """<mujoco model="thing">
  <asset>
    <mesh name="visual" file="visual.stl"/>
    <texture name="tex" type="2d" file="missing.png"/>
    <material name="mat" texture="tex"/>
  </asset>
  <worldbody>
    <body name="thing" pos="0.3 0 0">
      <geom type="mesh" mesh="visual" material="mat" contype="0" conaffinity="0" group="2"/>
      <geom type="box" size="0.05 0.05 0.05" pos="-0.05 0 0"/>
      <geom type="box" size="0.05 0.05 0.05" pos="0.05 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_an_mjcf_object_model_collides_as_its_own_parts(tmp_path):
    a = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    a.apply_translation((-0.05, 0, 0))
    b = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    b.apply_translation((0.045, 0, 0))  # overlaps the box: one solid, x in [-0.1, 0.095]
    visual = trimesh.boolean.union([a, b], engine="manifold")
    visual.export(tmp_path / "visual.stl")
    path = tmp_path / "thing.xml"
    path.write_text(MJCF)  # its texture file is missing: the hand feels no colour, so it reads
    read = read_mesh(path)
    assert read.given_parts and read.source.startswith("MJCF model: 1 visual geoms, 2 collision geoms")
    obj = read.obj
    assert isinstance(obj, PatchedMesh) and obj.size == pytest.approx((3.9, 2.0, 2.0), abs=0.02)
    parts = obj.collision_parts()
    assert parts.given and len(parts.parts) == 2
    # the two boxes, in the object's frame (cells), cover x in [0, 4] (past the visual's 3.9)
    lo = min(v[:, 0].min() for v, _ in parts.parts)
    hi = max(v[:, 0].max() for v, _ in parts.parts)
    assert (lo, hi) == pytest.approx((0.0, 4.0), abs=1e-5)


def test_a_broken_mjcf_is_one_line_naming_the_file(tmp_path, haptics):
    path = tmp_path / "bad.xml"
    path.write_text("<mujoco><worldbody><geom type='mesh' mesh='nothing'/></worldbody></mujoco>")
    with pytest.raises(BadMesh, match="MuJoCo cannot read"):
        read_mesh(path)
    out = tmp_path / "out.json"
    r = haptics("explore", "--object", path, "--world", "mujoco", "--steps", "10", "--out", out)
    assert r.code == 2 and str(path) in r.err and len(r.err.strip().splitlines()) == 1
    assert not out.exists()


def test_mesh_info_reports_repairs_size_in_cm_and_pieces(tmp_path, haptics):
    path = tmp_path / "snowman.stl"
    trimesh.util.concatenate([sphere(0.1, 3), sphere(0.1, 3, (0.1, 0.0, 0.0))]).export(path)
    r = haptics("mesh-info", path, "--json")
    assert r.code == 0
    info = json.loads(r.out)
    assert [s["name"] for s in info["repairs"]] == ["merge vertices", "union parts"]  # STL repeats corners
    assert info["size_cm"] == pytest.approx([30.0, 20.0, 20.0], abs=0.5)
    assert info["pieces"] == 1 and info["deviation"] < 0.05
    r = haptics("mesh-info", path)
    assert "repair: union parts: 2 closed pieces joined into 1" in r.out and "= 30 x 20 x 20 cm" in r.out
