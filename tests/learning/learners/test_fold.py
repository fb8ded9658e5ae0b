"""The folding learner (issue 19): folding a walk by hand-computed cases, inverse events and the
learned automaton against the world's own minimal quotient, and the refusals the loop tells it."""

from __future__ import annotations

import math

import numpy as np

from haptics.objects import draw_landmarks, parse_object
from haptics.worlds import reference_world
from learning.explore import ExploreConfig, explore
from learning.learners.fold import FoldConfig, FoldLearner, Walk, fold, learn_inverses
from studies.structure import minimal_quotient, structure_of

NO_BREAK = np.zeros(6, bool)


def test_folding_identifies_successors_and_scores_the_feelings_made_one():
    """Six steps felt 0 1 0 1 0 1, each after event 0: one state of each feeling explains them.
    Merging steps 0 and 2 folds (1, 3), then (2 with 4), then (3 with 5): four unions, each of a
    feeling felt 3 times in 6, so log 2 nats each."""
    walk = Walk(np.zeros(6, int), np.array([0, 1, 0, 1, 0, 1]), np.zeros(6, int), NO_BREAK, {})
    assert math.isclose(walk.trial(0, 2), 4 * math.log(2))
    assert len(walk.classes()) == 6  # a trial leaves the walk as it was
    assert walk.merge(0, 2) > 0
    assert sorted(np.unique(walk.labels(), return_counts=True)[1]) == [3, 3]


def test_a_contradiction_is_found_and_leaves_the_walk_unchanged():
    """Felt 0 1 0 1 0 2: steps 0 and 2 being one state makes 1, 3 and 5 one, and 5 feels otherwise."""
    walk = Walk(np.zeros(6, int), np.array([0, 1, 0, 1, 0, 2]), np.zeros(6, int), NO_BREAK, {})
    before = (list(walk.parent), [dict(n) for n in walk.next])
    assert walk.trial(0, 2) == -1
    assert (walk.parent, walk.next) == before
    # An action refused at one step and allowed at another: not one state either.
    refused = np.array([0, 0, 1 << 0, 0, 0, 0])  # event 0 refused at step 2, allowed at step 0
    walk = Walk(np.zeros(6, int), np.array([0, 1, 0, 1, 0, 1]), refused, NO_BREAK, {})
    assert walk.trial(0, 2) == -1


def test_an_inverse_event_folds_the_way_back_and_a_new_sequence_breaks_the_walk():
    """Events 1 (out) and 2 (back): step 2 is step 0 again; a reset before step 3 cuts its edge."""
    events, felt = np.array([-1, 1, 2, 1, 1, 1]), np.array([0, 1, 0, 1, 2, 3])
    starts = np.array([True, False, False, True, False, False])
    walk = Walk(events, felt, np.zeros(6, int), starts, {1: 2, 2: 1})
    assert walk.next[0] == {1: 1} and walk.next[1] == {2: 0}  # the first edge of an event is kept
    assert walk.next[2] == {1: 1} and walk.next[3] == {1: 4}  # 2 -> 3 is no edge: a new sequence
    assert math.isclose(walk.merge(0, 2), math.log(3))  # one union of a feeling felt 2 times in 6
    assert walk.find(0) == walk.find(2) and len(walk.classes()) == 5


def test_a_feeling_with_too_many_classes_to_compare_still_merges_when_nothing_else_can():
    """Felt 0 1 2 0 1 2 0 1 2 after event 0: three classes of each feeling, three pairs each, over
    ``max_pairs`` = 1. With no other feeling to merge, the two largest of each are compared, and
    folding them makes one state per feeling (each union log 3 nats, six of them)."""
    events, felt = np.zeros(9, int), np.tile([0, 1, 2], 3)
    starts, refused = np.zeros(9, bool), np.zeros(9, int)
    assert len(set(fold(events, felt, refused, starts, FoldConfig(evidence=1.0, max_pairs=1)))) == 3


def uniform_walk(world, steps, rng):
    """Uniformly random tries until one is allowed, as the learner would feel them."""
    n_actions = world.next.shape[1]
    q = int(rng.integers(world.n_states))
    events, felt, refused, states = [-1], [int(world.symbol[q])], [], [q]
    for _ in range(steps - 1):
        mask = 0
        for a in rng.permutation(n_actions):
            if world.next[q, a] >= 0:
                break
            mask |= 1 << int(a)
        refused.append(mask)
        q = int(world.next[q, a])
        events.append(int(a))
        felt.append(int(world.symbol[q]))
        states.append(q)
    refused.append(0)
    return np.array(events), np.array(felt), np.array(refused), np.array(states)


def cube(landmarks: int, hand: str = "articulated"):
    box = parse_object("cube")
    lm = draw_landmarks(box.n_locations, landmarks, np.random.default_rng(0))
    return structure_of(reference_world(box, hand, [lm]).automaton())


def test_inverse_events_learnt_from_the_walk_are_the_worlds():
    """Against the automaton itself: b undoes a from every state a is allowed in."""
    for hand in ("articulated", "unarticulated"):
        world = cube(4, hand)
        events, felt, refused, _ = uniform_walk(world, 4000, np.random.default_rng(1))
        learnt = learn_inverses(events, felt, refused, np.zeros(len(felt), bool))
        true = {}
        for a in range(world.next.shape[1]):
            from_a = np.flatnonzero(world.next[:, a] >= 0)
            for b in range(world.next.shape[1]):
                if (world.next[world.next[from_a, a], b] == from_a).all():
                    true[a] = b
        assert learnt == true, hand


def test_the_learned_automaton_is_the_minimal_quotient_with_twelve_landmarks():
    """On the cube with 12 landmarks (192 states, all told apart), an 8000-step walk folds into
    exactly the classes of the world's minimal quotient: every learned state is one true class and
    every true class one learned state."""
    world = cube(12)
    events, felt, refused, states = uniform_walk(world, 8000, np.random.default_rng(2))
    labels = fold(events, felt, refused, np.zeros(len(felt), bool), FoldConfig())
    true = minimal_quotient(world)[states]
    pairs = np.unique(np.stack([labels, true]), axis=1)
    assert len(np.unique(labels)) == len(np.unique(true)) == pairs.shape[1] == 192


class Spy(FoldLearner):
    """The folding learner, beside the true state of each step it was given (for the test)."""

    world = None

    def step(self, x, active=None):
        self.true = getattr(self, "true", [])
        self.true.append(int(self.world.state[0]))
        return super().step(x, active)


def test_the_loop_tells_the_learner_every_action_refused_where_it_was_refused():
    box = parse_object("cube")
    world = reference_world(box, "articulated", [draw_landmarks(box.n_locations, 4, np.random.default_rng(0))])
    config = ExploreConfig(steps=300, window=100, heldout_steps=0, learner=FoldConfig(units=100, first_fit=1000))
    learner = {}

    def build(w, rngs):
        Spy.world = w
        learner["it"] = Spy(config.learner, w.input_size, len(w.action_names), rngs)
        return learner["it"]

    explore(lambda rngs: world, [0], config, learner=build)
    spy, automaton = learner["it"], world.automaton()
    masks = np.array(spy.refusals[0])
    assert (masks > 0).mean() > 0.1  # the hand was refused often enough for this to test something
    for state, mask in zip(spy.true, masks, strict=True):
        refused = {a for a in range(10) if mask >> a & 1}
        assert refused <= set(np.flatnonzero(automaton.next[state] < 0))
