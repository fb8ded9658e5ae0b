"""The planner on a learned automaton (the ``plan`` mode): its values by hand, its runs on the
cube against the shortest path the rules give and the random walk with memory."""

import numpy as np
import pytest

from haptics.objects import draw_landmarks, parse_object
from haptics.rules import compile_rules, rules_for
from haptics.worlds import reference_world
from learning.learners.fold import FoldConfig, fold
from learning.reach import BadReachConfig, ReachConfig, new_state, random_walk_with_memory, reach_learner, run
from learning.reach.planner import values
from learning.seeding import streams

CUBE = parse_object("cube")


def test_values_by_hand():
    """A chain 0 -a-> 1 -a-> 2 (the goal); action b never seen allowed. From 0: a then a, 2
    attempts; b costs its attempt and leaves the hand at 0 (1 + 2). Where the goal is felt half
    the time, a state's value is halved."""
    T = np.zeros((2, 3, 3))
    T[0, 0, 1] = T[0, 1, 2] = T[0, 2, 2] = 1.0
    q = values(T, np.array([0.0, 0.0, 1.0]), cap=100)
    np.testing.assert_allclose(q[:, :2], [[2.0, 1.0], [3.0, 2.0]])
    q = values(T, np.array([0.0, 0.5, 1.0]), cap=100)
    np.testing.assert_allclose(q[0, :2], [1.5, 1.0])  # V(1) = 0.5 * (1 + V(2)) = 0.5
    np.testing.assert_allclose(values(np.zeros((2, 3, 3)), np.zeros(3), cap=7), 7.0)  # nothing known: the cap


def test_one_start_makes_first_steps_after_one_event_one_state():
    """Two sequences that began with event 1 then felt event 2: their first steps are one state,
    and by determinism so are their second steps. Without the one start they stay apart (the
    evidence asked is more than the walk has)."""
    events, felt = np.array([1, 2, 1, 2]), np.array([0, 1, 0, 1])
    starts, refused = np.array([True, False, True, False]), np.zeros(4, int)
    labels = fold(events, felt, refused, starts, FoldConfig(one_start=True, evidence=1e9))
    assert labels[0] == labels[2] and labels[1] == labels[3] and labels[0] != labels[1]
    assert len(set(fold(events, felt, refused, starts, FoldConfig(evidence=1e9)))) == 4


def test_the_plan_mode_needs_a_learner_with_an_automaton():
    with pytest.raises(BadReachConfig, match="plan"):
        ReachConfig(mode="plan", learner=reach_learner("msom"))
    assert ReachConfig(mode="plan", learner=reach_learner("fold")).learner.one_start


def test_the_planner_on_the_folded_cube_walks_near_the_shortest_path():
    """Cube, 12 landmarks: after 50 epochs of exploration the planner's epochs take at most 2
    attempts more than the shortest legal sequence (the rules' BFS), and fewer than the random
    walk with memory over the same epochs."""
    seeds = [0]
    world = reference_world(CUBE, "articulated", [draw_landmarks(24, 12, streams(s).landmarks) for s in seeds])
    world.reset("rl")
    cfg = ReachConfig(epochs=60, representation_epochs=50, mode="plan", learner=reach_learner("fold"))
    result = run(new_state(world, seeds, cfg), world)
    planned = result.attempts[0, 50:]
    shortest = len(compile_rules(rules_for("articulated", CUBE)).shortest_to_goal())

    def bare(n):
        return reference_world(CUBE, "articulated", [draw_landmarks(24, 0, np.random.default_rng(0))] * n)

    walked, _ = random_walk_with_memory(bare, seeds, 60, cfg.max_attempts)
    assert planned.max() <= shortest + 2
    assert planned.mean() < walked[0, 50:].mean()
