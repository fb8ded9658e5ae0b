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


def test_separate_objects_take_the_largest_and_every_piece_offered_is_taken(tmp_path, haptics):
    big, box, small = sphere(0.1), trimesh.creation.box(extents=(0.12, 0.12, 0.12)), sphere(0.06, 3, (0.8, 0, 0))
    box.apply_translation((0.4, 0.0, 0.0))
    path = tmp_path / "three.stl"
    trimesh.util.concatenate([small, big, box]).export(path)
    default = read_mesh(path)  # the largest, by the volume of its hull, with what is left out
    assert default.pieces == 3 and default.mesh.volume == pytest.approx(big.volume, rel=1e-6)
    (choose,) = (s for s in default.steps if s.name == "choose piece")
    assert (
        "object 1 of 3" in choose.detail and "2 other objects left out (the largest 12 x 12 x 12 cm)" in choose.detail
    )
    # Follow the advice printed: every piece it offers is taken, and is the piece it says.
    volumes = [big.volume, box.volume, small.volume]
    for k in (1, 2, 3):
        r = haptics("mesh-info", path, "--piece", str(k), "--json")
        assert r.code == 0, r.err
        assert read_mesh(path, piece=k).mesh.volume == pytest.approx(volumes[k - 1], rel=1e-6)
    with pytest.raises(BadMesh, match=r"--piece 4: the file holds 3 separate objects \(1 to 3\)"):
        read_mesh(path, piece=4)


def test_a_chosen_piece_in_several_shells_is_still_one_object(tmp_path):
    """The skull and jaw of a model: the chosen object is itself two shells 3 mm apart."""
    a, b = sphere(0.05, 3), sphere(0.05, 3, (0.103, 0, 0))
    far = sphere(0.03, 2, (0.5, 0, 0))
    path = tmp_path / "skull.obj"
    trimesh.util.concatenate([a, b, far]).export(path)
    read = read_mesh(path)
    assert read.pieces == 2 and "remesh whole" in names(read)
    assert read.mesh.is_watertight and len(read.mesh.split(only_watertight=False)) == 1
    assert read.obj.n_locations > 0  # patches cut on one connected surface


def test_shells_a_few_millimetres_apart_are_one_object_remeshed_as_a_whole(tmp_path):
    r, gap = 0.05, 0.003  # two balls 3 mm apart: one object (a kettle's lid on its body)
    path = tmp_path / "apart.stl"
    trimesh.util.concatenate([sphere(r, 4), sphere(r, 4, (2 * r + gap, 0, 0))]).export(path)
    read = read_mesh(path)
    (step,) = (s for s in read.steps if s.name == "remesh whole")
    assert read.pieces == 1 and step.deviation <= MAX_DEVIATION
    assert read.mesh.is_watertight and len(read.mesh.split(only_watertight=False)) == 1
    # The two balls and the bridge across the gap: at least both balls, at most both and a
    # cylinder of the closing's reach (the gap, a ball's radius wide) between them.
    two = 2 * (4 / 3) * np.pi * r**3
    assert 0.97 * two <= read.mesh.volume <= two + np.pi * r**2 * gap * 1.5
    assert read.mesh.extents[0] == pytest.approx(4 * r + gap, abs=0.004)


def test_nested_shells_and_cavities_leave_the_outer_surface(tmp_path):
    outer, inner = sphere(0.1, 3), sphere(0.05, 3)
    path = tmp_path / "nested.stl"  # a liner inside a ball: one object, the ball
    trimesh.util.concatenate([outer, inner]).export(path)
    read = read_mesh(path)
    assert read.pieces == 1 and read.mesh.volume == pytest.approx(outer.volume, rel=0.01)
    cavity = trimesh.Trimesh(inner.vertices, inner.faces[:, ::-1])  # facing inwards: a hollow ball
    path = tmp_path / "hollow.stl"
    trimesh.util.concatenate([outer, cavity]).export(path)
    read = read_mesh(path)
    assert read.pieces == 1 and read.mesh.volume == pytest.approx(outer.volume, rel=0.01)
    assert len(read.mesh.split(only_watertight=False)) == 1 and isinstance(read.obj, PatchedMesh)


def test_open_shells_that_cross_become_one_solid(tmp_path):
    """A low-poly kettle: an open body (no lid, one wall) and a handle shell pushed through it."""
    body = open_cup(0.06, 0.12)
    handle = trimesh.creation.torus(major_radius=0.04, minor_radius=0.008)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    handle.apply_translation((0.07, 0.0, 0.0))  # through the wall at x = 0.06
    path = tmp_path / "kettle.obj"
    trimesh.util.concatenate([body, handle]).export(path)
    read = read_mesh(path)
    assert read.pieces == 1 and read.mesh.is_watertight
    assert len(read.mesh.split(only_watertight=False)) == 1
    assert read.obj.size[0] == pytest.approx((0.06 + 0.07 + 0.048) / CELL, abs=0.15)  # body to handle's far side
    assert read.deviation <= MAX_DEVIATION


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


@pytest.mark.parametrize(
    ("extent", "suffix", "unit", "cm"),
    [
        ((10.3, 5.3, 2.4), ".obj", "cm", 10.3),  # a scanned butter box, in cm
        ((117.0, 60.0, 20.0), ".stl", "mm", 11.7),  # a robot palm link, in mm
        ((117.0, 60.0, 20.0), ".obj", "mm", 11.7),  # in cm it would be 1.17 m: too large a thing to hold
        ((43.7, 42.6, 24.2), ".stl", "mm", 4.37),  # a CAD gear: STL files are mostly mm
        ((43.7, 42.6, 24.2), ".ply", "cm", 43.7),  # the same numbers in a scan's format: cm first
        ((0.126, 0.09, 0.1), ".obj", "m", 12.6),  # a mug, in metres
        ((1.5, 0.1, 0.06), ".obj", "m", 150.0),  # 1.5 m: pybullet's torus is as large
    ],
)
def test_the_unit_is_the_one_that_makes_the_size_plausible(tmp_path, extent, suffix, unit, cm):
    path = tmp_path / f"thing{suffix}"
    ball = trimesh.creation.icosphere(subdivisions=3)
    ball.apply_scale(np.array(extent) / 2)  # an ellipsoid of that extent: a curved object
    ball.export(path)
    read = read_mesh(path)
    assert read.scale_from.split(":")[0].split(",")[0] == ("metres" if unit == "m" else unit)
    assert 5 * max(read.obj.size) == pytest.approx(cm, rel=0.01)


def test_no_plausible_unit_fits_the_hand_and_says_so_a_given_unit_wins(tmp_path):
    path = tmp_path / "huge.obj"
    sphere(2500.0).export(path)  # 5 000 units: 5 km, 50 m, 5 m: none plausible
    fitted = read_mesh(path)
    assert fitted.scale_from.startswith("fitted to 20 cm") and "in mm 5 m" in fitted.scale_from
    assert max(fitted.obj.size) == pytest.approx(4.0)
    told = read_mesh(path, scale=0.002)
    assert told.scale_from == "--scale" and told.obj.size == pytest.approx((10.0, 10.0, 10.0), rel=0.01)
    with pytest.raises(BadMesh, match="31266 cells of surface, more than 4000"):
        read_mesh(path, units="mm")  # 5 m across


def test_an_object_model_is_in_metres_whatever_its_size(tmp_path):
    trimesh.creation.box(extents=(0.012, 0.3, 0.2)).export(tmp_path / "visual.stl")
    path = tmp_path / "flat.xml"  # 1.2 x 30 x 20 cm: as metres, though an STL alone would be mm
    path.write_text(
        MJCF.replace('<geom type="box" size="0.05 0.05 0.05" pos="-0.05 0 0"/>', "").replace(
            '<geom type="box" size="0.05 0.05 0.05" pos="0.05 0 0"/>', '<geom type="box" size="0.006 0.15 0.1"/>'
        )
    )
    read = read_mesh(path)
    assert read.scale_from.startswith("metres") and 5 * np.array(read.obj.size) == pytest.approx((1.2, 30, 20), abs=0.1)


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
    assert read.given_parts and read.source.startswith("MJCF model: 1 visual geom, 2 collision geoms")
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
    assert "welded (an STL file repeats each triangle's corners)" in r.out


def test_a_warning_is_one_line_in_the_tools_words(tmp_path, haptics, monkeypatch):
    import warnings

    from studies import describe

    path = tmp_path / "ball.stl"
    sphere(0.1, 2).export(path)
    real = describe.describe_read

    def warned(read):
        warnings.warn("a poor convex decomposition:\n  volume off", UserWarning, stacklevel=1)
        return real(read)

    monkeypatch.setattr(describe, "describe_read", warned)
    r = haptics("mesh-info", path)
    assert r.code == 0 and r.err.strip() == "haptics mesh-info: warning: a poor convex decomposition: volume off"


def test_an_mjcf_model_whose_visual_mesh_falls_apart_is_its_collision_geoms(tmp_path):
    """A book model: its visual mesh is six slabs that do not touch, its physics one box."""
    slabs = []
    for k in range(6):
        slab = trimesh.creation.box(extents=(0.03, 0.2, 0.15))
        slab.apply_translation((k * 0.05 - 0.125, 0, 0))  # 2 cm apart: separate objects, as a mesh
        slabs.append(slab)
    trimesh.util.concatenate(slabs).export(tmp_path / "visual.stl")
    path = tmp_path / "book.xml"
    path.write_text(
        MJCF.replace('<geom type="box" size="0.05 0.05 0.05" pos="-0.05 0 0"/>', "").replace(
            '<geom type="box" size="0.05 0.05 0.05" pos="0.05 0 0"/>', '<geom type="box" size="0.14 0.1 0.075"/>'
        )
    )
    read = read_mesh(path)
    assert names(read)[0] == "collision surface" and "6 separate objects" in read.steps[0].detail
    assert read.pieces == 1 and 5 * np.array(read.obj.size) == pytest.approx((28, 20, 15), abs=0.1)


URDF = """<?xml version="1.0"?>
<robot name="duck">
  <link name="base">
    <inertial><mass value="0.1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="0"/></inertial>
    <visual><geometry><mesh filename="parts.obj" scale="0.05 0.05 0.05"/></geometry></visual>
    <collision><geometry><mesh filename="parts.obj" scale="0.05 0.05 0.05"/></geometry></collision>
  </link>
</robot>
"""


def test_a_urdf_object_is_read_whole_at_its_scale(tmp_path):
    """pybullet's objects: a URDF scaling an OBJ of several objects (each a convex hull), with an
    inertia MuJoCo would refuse. MuJoCo's own OBJ reader keeps only the first object of the file."""
    a, b = sphere(1.0, 2), sphere(1.0, 2, (1.5, 0, 0))  # overlapping: a 3.5 x 2 x 2 unit blob
    scene = trimesh.Scene()
    scene.add_geometry(a, geom_name="a")
    scene.add_geometry(b, geom_name="b")
    (tmp_path / "parts.obj").write_text(trimesh.exchange.obj.export_obj(scene))
    path = tmp_path / "duck.urdf"
    path.write_text(URDF)
    read = read_mesh(path)
    assert read.source.startswith("URDF model") and read.scale_from.startswith("metres")
    assert 5 * np.array(read.obj.size) == pytest.approx((17.5, 10, 10), abs=0.2)  # 0.05 x the file, in cm
