"""Objects: locations, adjacency, geodesic distances, symmetry orbits, landmarks."""

import numpy as np
import pytest

from haptics.objects import BadObject, Box, draw_landmarks, parse_object


def naive_geodesic(box: Box) -> np.ndarray:
    """Floyd-Warshall on an independent adjacency rule: square centres (doubled coordinates) of
    one face at squared distance 4 share an edge; of two faces at squared distance 2, a box edge.
    (On a box one cell thick, opposite faces are also at squared distance 4.)"""
    c = np.array([loc.centre for loc in box.locations])
    face = np.array([loc.face for loc in box.locations])
    d2 = ((c[:, None, :] - c[None, :, :]) ** 2).sum(-1)
    same = face[:, None] == face[None, :]
    g = np.where((same & (d2 == 4)) | (~same & (d2 == 2)), 1.0, np.inf)
    np.fill_diagonal(g, 0.0)
    for k in range(len(c)):
        g = np.minimum(g, g[:, [k]] + g[[k], :])
    return g


@pytest.mark.parametrize(
    ("spec", "size", "n"),
    [("cube", (2, 2, 2), 24), ("cuboid", (3, 2, 1), 22), ("1x1x1", (1, 1, 1), 6), ("4x3x2", (4, 3, 2), 52)],
)
def test_locations_count_the_surface_squares(spec, size, n):
    box = parse_object(spec)
    assert box.size == size
    assert box.n_locations == n == 2 * (size[0] * size[1] + size[1] * size[2] + size[0] * size[2])
    assert [loc.id for loc in box.locations] == list(range(n))


@pytest.mark.parametrize("spec", ["cube", "cuboid", "1x1x1", "3x3x3", "4x1x2"])
def test_every_square_has_four_edge_neighbours(spec):
    box = parse_object(spec)
    for loc in box.locations:
        assert len(box.neighbours(loc.id)) == 4 or spec == "1x1x1"
        assert all(loc.id in box.neighbours(j) for j in box.neighbours(loc.id))


@pytest.mark.parametrize("spec", ["cube", "cuboid", "1x1x1", "3x3x3", "4x1x2"])
def test_geodesic_matches_an_independent_floyd_warshall(spec):
    box = parse_object(spec)
    np.testing.assert_array_equal(box.geodesic(), naive_geodesic(box))


def test_cube_geodesics_worked_by_hand():
    box = parse_object("cube")
    g = box.geodesic()
    ids = {(loc.face, loc.u, loc.v): loc.id for loc in box.locations}
    # Same face: the diagonal neighbour is two hops away.
    assert g[ids["+z", 0, 0], ids["+z", 1, 1]] == 2
    # Across the edge x = 2 of the top: (+z, 1, 0) touches (+x, 0, 1), the top row of +x.
    assert g[ids["+z", 1, 0], ids["+x", 0, 1]] == 1
    assert g[ids["+z", 0, 0], ids["+x", 0, 1]] == 2
    # The RL start square to the RL goal square: over the top, down +x, across the bottom.
    assert g[ids["+z", 0, 0], ids["-z", 1, 1]] == 5
    assert g.max() == 5
    # Distance profile of a corner square, counted by hand: 4 neighbours (two on the top, one
    # on each of -x and -y), 7 at two hops, and symmetric about the antipode: 1+4+7+7+4+1 = 24.
    assert np.bincount(g[ids["+z", 0, 0]]).tolist() == [1, 4, 7, 7, 4, 1]


@pytest.mark.parametrize(("spec", "orbits"), [("cube", 1), ("cuboid", 6), ("3x3x3", 3), ("1x1x1", 1), ("4x3x2", 13)])
def test_symmetry_orbits_without_landmarks(spec, orbits):
    box = parse_object(spec)
    labels = box.symmetry_orbits()
    assert len(set(labels.tolist())) == orbits


def test_cuboid_orbits_worked_by_hand():
    box = parse_object("cuboid")
    labels = box.symmetry_orbits()
    ids = {(loc.face, loc.u, loc.v): loc.id for loc in box.locations}
    # 180-degree turns about x, y, z: the end squares of the long side faces form one orbit of
    # four, their middle squares an orbit of two, the four end faces an orbit of four.
    assert labels[ids["+y", 0, 0]] == labels[ids["+y", 2, 0]] == labels[ids["-y", 0, 0]] == labels[ids["-y", 2, 0]]
    assert labels[ids["+y", 1, 0]] == labels[ids["-y", 1, 0]] != labels[ids["+y", 0, 0]]
    assert len({labels[ids[f, u, 0]] for f in ("+x", "-x") for u in (0, 1)}) == 1
    assert sorted(np.bincount(labels).tolist()) == [2, 4, 4, 4, 4, 4]


def test_a_landmark_breaks_the_cube_symmetry():
    box = parse_object("cube")
    # No rotation of the 2x2x2 cube but the identity fixes a square: every square its own orbit.
    assert len(set(box.symmetry_orbits([5]).tolist())) == 24
    # On the 3x3x3 cube, the four quarter turns about z fix the centre of the top.
    big = parse_object("3x3x3")
    top_centre = next(loc.id for loc in big.locations if (loc.face, loc.u, loc.v) == ("+z", 1, 1))
    sizes = np.bincount(big.symmetry_orbits([top_centre]))
    assert sorted(set(sizes.tolist())) == [1, 4]


def test_rotations_of_the_cube_and_cuboid():
    assert len(parse_object("cube").rotations()) == 24
    assert len(parse_object("cuboid").rotations()) == 4
    assert len(parse_object("2x2x1").rotations()) == 8


@pytest.mark.parametrize("spec", ["0x2x2", "2x-1x2", "2x2", "sphere", "", "2x2x2x2"])
def test_bad_object_specs_name_the_problem(spec):
    with pytest.raises(BadObject):
        parse_object(spec)


def test_landmarks_are_distinct_seeded_and_bounded():
    a = draw_landmarks(24, 12, np.random.default_rng(7))
    b = draw_landmarks(24, 12, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    assert len(set(a.tolist())) == 12 and a.min() >= 0 and a.max() < 24
    assert draw_landmarks(24, 0, np.random.default_rng(0)).size == 0
    assert sorted(draw_landmarks(24, 24, np.random.default_rng(0)).tolist()) == list(range(24))
    for k in (-1, 25):
        with pytest.raises(ValueError, match="between 0 and 24"):
            draw_landmarks(24, k, np.random.default_rng(0))


def test_landmark_draws_are_uniform():
    rng = np.random.default_rng(0)
    counts = np.zeros(22)
    for _ in range(4000):
        counts[draw_landmarks(22, 4, rng)] += 1
    from scipy import stats

    assert stats.chisquare(counts).pvalue > 1e-3
