"""Place metrics on constructed hit maps, worked by hand."""

import numpy as np
import pytest

from learning.metrics import HitMap, chance, expected_geodesic, symmetry_ceiling, top_h_hit, window_mean

# A path of three locations 0 - 1 - 2: geodesic distances by hand.
PATH = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]])


def test_posterior_from_a_constructed_hit_map():
    hits = HitMap(batch=1, units=2, locations=3)
    # unit 0 won 3 times at location 0 and once at location 1; unit 1 never won.
    for loc in (0, 0, 0, 1):
        hits.add(np.array([0]), np.array([loc]))
    np.testing.assert_allclose(hits.location_given_unit()[0], [[0.75, 0.25, 0.0], [1 / 3, 1 / 3, 1 / 3]])
    post = hits.posterior(np.array([[0.6, 0.4]]))
    want = 0.6 * np.array([0.75, 0.25, 0.0]) + 0.4 * np.full(3, 1 / 3)
    np.testing.assert_allclose(post[0], want)
    # Most probable is 0: a hit at 0, a miss at 1 and 2.
    assert top_h_hit(post, np.array([0]), 1).tolist() == [1.0]
    assert top_h_hit(post, np.array([2]), 1).tolist() == [0.0]
    assert top_h_hit(post, np.array([1]), 2).tolist() == [1.0]
    # D = sum_o g(o, actual) p(o): actual 2 -> 2 p0 + 1 p1.
    np.testing.assert_allclose(expected_geodesic(post, np.array([2]), PATH), [2 * want[0] + want[1]])


def test_ties_score_their_expected_value():
    post = np.array([[0.25, 0.25, 0.25, 0.25], [0.5, 0.25, 0.25, 0.0]])
    np.testing.assert_allclose(top_h_hit(post, np.array([3, 1]), 1), [0.25, 0.0])
    np.testing.assert_allclose(top_h_hit(post, np.array([3, 1]), 2), [0.5, 0.5])
    np.testing.assert_allclose(top_h_hit(post, np.array([3, 2]), 3), [0.75, 1.0])


def test_frozen_hit_map_does_not_count():
    hits = HitMap(1, 2, 3)
    hits.frozen = True
    hits.add(np.array([1]), np.array([2]))
    assert hits.counts.sum() == 0


def test_window_mean_matches_a_naive_loop():
    rng = np.random.default_rng(0)
    series = rng.random((2, 50))
    got = window_mean(series, 7)
    for b in range(2):
        for t in range(50):
            assert got[b, t] == pytest.approx(series[b, max(0, t - 6) : t + 1].mean())


def test_chance_levels():
    lv = chance(PATH, 2)
    assert lv.p_max == pytest.approx(1 / 3) and lv.p_max_top == pytest.approx(2 / 3)
    assert lv.d_geodesic == pytest.approx(8 / 9)


def test_symmetry_ceiling_worked_by_hand():
    # Orbits {0, 2} (mirror images) and {1}; visits 6, 3, 1.
    orbits = np.array([0, 1, 0])
    lv = symmetry_ceiling(orbits, np.array([6, 3, 1]), PATH, 1)
    assert lv.p_max == pytest.approx(0.6 + 0.3)  # the more visited of 0 and 2, and 1 itself
    # D floor: orbit {0, 2} best guessed at 0: 0.6 * 0 + 0.1 * 2; orbit {1} exactly: 0.
    assert lv.d_geodesic == pytest.approx(0.2)
    # Uniform visits: the ceiling is (orbits) / (locations).
    assert symmetry_ceiling(orbits, np.array([5, 5, 5]), PATH, 1).p_max == pytest.approx(2 / 3)
    assert symmetry_ceiling(np.array([0, 0, 0]), np.array([5, 5, 5]), PATH, 1).p_max == pytest.approx(1 / 3)
    with pytest.raises(ValueError, match="no visits"):
        symmetry_ceiling(orbits, np.zeros(3, int), PATH, 1)
