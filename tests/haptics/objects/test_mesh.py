"""User meshes: polycube geometry and rules against independent answers, mesh import and
validation, ``mesh-info``, and the physics hand on a polycube agreeing with its rules."""

import itertools
import json

import numpy as np
import pytest
import trimesh

from haptics.objects import BadObject, Box, Polycube, parse_object
from haptics.objects.mesh import BadMesh, load_object
from haptics.physics.check import check_pairs
from haptics.physics.scene import polycube_mesh
from haptics.rules import ArticulatedRules, UnarticulatedRules, compile_rules
from studies.cli import main

L_CELLS = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (0, 0, 2)]
CUP_CELLS = [(i, j, 0) for i in range(3) for j in range(3)] + [
    (i, j, 1) for i in range(3) for j in range(3) if (i, j) != (1, 1)
]


def union_of_cells(cells, cell=1.0) -> trimesh.Trimesh:
    """An independent mesh of the same object: each cell's faces that no other cell covers,
    cut from trimesh's own unit box (no code shared with the project)."""
    unit = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    cells = {tuple(c) for c in cells}
    vertices, faces = [], []
    for c in cells:
        for f, n in zip(unit.faces, unit.face_normals, strict=True):
            beyond = tuple(int(x) for x in np.array(c) + np.round(n).astype(int))
            if beyond in cells:
                continue
            k = len(vertices)
            vertices += list((unit.vertices[f] + np.array(c) + 0.5) * cell)
            faces.append([k, k + 1, k + 2])
    mesh = trimesh.Trimesh(np.array(vertices), np.array(faces), process=True)
    mesh.merge_vertices()
    return mesh


def test_a_full_polycube_is_the_box():
    for size in [(1, 1, 1), (2, 2, 2), (3, 2, 1), (4, 1, 2)]:
        box = Box(size)
        cube = Polycube(list(itertools.product(*(range(s) for s in size))))
        assert cube.is_box
        assert [loc.centre for loc in cube.locations] == [loc.centre for loc in box.locations]
        np.testing.assert_array_equal(cube.geodesic(), box.geodesic())
        assert len(cube.rotations()) == len(box.rotations())
        for rules in (ArticulatedRules, UnarticulatedRules):
            a, b = compile_rules(rules(cube)), compile_rules(rules(box))
            np.testing.assert_array_equal(a.next, b.next)


def test_polycube_squares_are_the_exposed_faces_and_each_has_four_neighbours():
    for cells in (L_CELLS, CUP_CELLS, [(0, 0, 0), (1, 0, 0), (1, 0, 1)]):
        cube = Polycube(cells)
        mesh = union_of_cells(cells)
        assert cube.n_locations == round(mesh.area)  # one unit square per exposed face
        for i in range(cube.n_locations):
            nb = cube.neighbours(i)
            assert len(nb) == 4 and i not in nb
            assert all(i in cube.neighbours(j) for j in nb)  # symmetric
        g = cube.geodesic()
        assert np.isfinite(g).all() and (g == g.T).all()


def test_the_l_shape_by_hand():
    """The L's inner corner: a hand on the floor next to the wall cannot face the wall, and
    the wall square next to the floor is one hop away (a concave edge), not three."""
    cube = Polycube(L_CELLS)
    floor = cube.location_at((3, 1, 2))  # top of cell (1, 0, 0)
    wall = cube.location_at((2, 1, 3))  # the +x face of cell (0, 0, 1)
    assert floor is not None and wall is not None
    assert wall in cube.neighbours(floor)
    rules = ArticulatedRules(cube)
    from haptics.rules import HandState

    facing_wall = HandState(normal=(0, 0, 1), palm=(3, 1, 2), heading=(-1, 0, 0))
    assert rules.kind(facing_wall) is None  # the finger would be inside the wall
    along = HandState(normal=(0, 0, 1), palm=(3, 1, 2), heading=(1, 0, 0))
    assert rules.kind(along) == "flat"
    assert len(cube.rotations()) == 2  # the identity and a half turn about the y axis


def test_an_open_box_has_a_floor_the_hand_cannot_reach():
    cube = Polycube(CUP_CELLS)
    table = compile_rules(ArticulatedRules(cube))
    floor = cube.location_at((3, 3, 2))
    assert floor is not None and floor not in set(table.location.tolist())  # a 1-cell hole, a 2-cell hand
    assert len(set(table.location.tolist())) == cube.n_locations - 1


def test_disconnected_cells_are_refused():
    with pytest.raises(BadObject, match="not connected"):
        Polycube([(0, 0, 0), (2, 0, 0)])


@pytest.mark.parametrize(("size", "suffix"), [((2, 2, 2), ".stl"), ((3, 2, 1), ".obj"), ((1, 4, 2), ".ply")])
def test_box_meshes_become_boxes_in_any_unit(tmp_path, size, suffix):
    mesh = trimesh.creation.box(extents=np.array(size) * 0.05)  # metres, centred on the origin
    path = tmp_path / f"b{suffix}"
    mesh.export(path)
    for obj in (load_object(path), load_object(path, units="m"), load_object(path, scale=20.0)):
        assert isinstance(obj, Box) and not isinstance(obj, Polycube)
        assert obj.size == size


def test_an_l_mesh_becomes_the_l_polycube(tmp_path):
    path = tmp_path / "L.glb"
    union_of_cells(L_CELLS, cell=0.05).export(path)
    obj = load_object(path)
    assert isinstance(obj, Polycube) and obj.cells == Polycube(L_CELLS).cells
    assert parse_object(str(path)).cells == obj.cells


def broken(tmp_path, kind):
    """A mesh file broken in one way, and what its error must say."""
    path = tmp_path / f"{kind}.ply"
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    if kind == "empty":
        path.write_text("ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\nend_header\n")
        return path, "empty"
    if kind == "nan":
        v = box.vertices.copy()
        v[0, 0] = np.nan
        trimesh.Trimesh(v, box.faces, process=False).export(path)
        return path, "NaN"
    if kind == "small_sphere":
        trimesh.creation.icosphere(subdivisions=2, radius=0.008).export(path)
        return path, "too small"
    if kind == "small":
        trimesh.creation.box(extents=(0.05, 0.05, 0.004)).export(path)  # a 4 mm sheet
        return path, "too small"
    if kind == "garbage":
        path.write_bytes(b"\x00\x01 not a mesh")
        return path, "cannot read"
    raise AssertionError(kind)


KINDS = ["empty", "nan", "small", "small_sphere", "garbage"]
"""What no repair can mend (the defects repair mends are in test_repair.py)."""


@pytest.mark.parametrize("kind", KINDS)
def test_broken_meshes_give_one_clear_error_naming_the_file(tmp_path, kind, haptics):
    path, needle = broken(tmp_path, kind)
    with pytest.raises(BadMesh, match=needle) as err:
        load_object(path, units="m" if kind.startswith("small") else None)
    assert str(path) in str(err.value)
    r = haptics("graph", "--object", path, *(["--units", "m"] if kind.startswith("small") else []))
    assert r.code == 2 and r.out == "" and needle in r.err and len(r.err.strip().splitlines()) == 1


def test_mesh_info_says_what_will_be_done(tmp_path, capsys):
    path = tmp_path / "cup.stl"
    union_of_cells(CUP_CELLS, cell=0.05).export(path)
    assert main(["mesh-info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["kind"] == "polycube" and info["cells"] == 17 and not info["convex"]
    assert info["size_cells"] == [3.0, 3.0, 2.0] and info["locations"] == 46
    assert info["reachable_locations"] == 45 and info["collision"] == "17 box geoms, one per cell"


@pytest.mark.mujoco
def test_the_physical_hand_agrees_with_the_rules_on_an_l_polycube():
    cube = Polycube(L_CELLS, "L")
    result = check_pairs(cube)
    assert result.n == len(compile_rules(ArticulatedRules(cube)).states) * 10
    assert result.agree == result.n, result.disagreements[:3]


def test_the_polycube_mesh_of_the_scene_is_the_object(tmp_path):
    cube = Polycube(CUP_CELLS)
    mesh = polycube_mesh(cube, 1.0)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(len(CUP_CELLS))
    path = tmp_path / "cup.obj"
    mesh.export(path)
    assert load_object(path).cells == cube.cells  # and it reads back as the same cells


def test_named_polycubes_parse_in_any_case_with_their_cells():
    """``--object L`` is the tests' L (its cells written out here, independently), whatever the case."""
    for spec in ("L", "l", " L "):
        obj = parse_object(spec)
        assert isinstance(obj, Polycube) and obj.name == "L" and obj.cells == Polycube(L_CELLS).cells
    assert parse_object("stairs").n_locations == 6 * 6 - 2 * 6  # six cells, six faces shared
    with pytest.raises(BadObject, match="L, T, U, stairs"):
        parse_object("teapot")
