"""The figures' geometry: the graph of a walk and its layout, against hand-computed cases."""

import numpy as np

from studies.figures import _layout, _walk_graph


def test_the_walk_graph_joins_consecutive_steps_but_not_across_a_new_sequence():
    labels = np.array([5, 7, 9, 7, 3])
    starts = np.array([True, False, False, True, False])  # step 3 begins a new sequence: no 9 - 7 edge from it
    nodes, adjacency = _walk_graph(labels, starts)
    assert nodes.tolist() == [3, 5, 7, 9]
    edges = {tuple(sorted((int(nodes[i]), int(nodes[j])))) for i, j in zip(*np.nonzero(adjacency), strict=True)}
    assert edges == {(5, 7), (7, 9), (3, 7)}


def test_a_path_is_laid_out_on_a_line_at_its_path_lengths():
    """Classical scaling recovers a path's distances exactly: 1 between neighbours, 3 end to end."""
    adjacency = np.zeros((4, 4), bool)
    for i in range(3):
        adjacency[i, i + 1] = adjacency[i + 1, i] = True
    xy = _layout(adjacency)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    np.testing.assert_allclose([d[0, 1], d[1, 2], d[2, 3], d[0, 3]], [1, 1, 1, 3], atol=1e-9)
