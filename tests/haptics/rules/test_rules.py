"""The reference rules against hand-worked cases and the feasibility study's counts."""

import pytest

from haptics.objects import parse_object
from haptics.rules import REFUSED, compile_rules
from haptics.rules import actions as act
from haptics.rules.hands import (
    BENT,
    FINGER_OVER,
    FLAT,
    PALM_OVER,
    ArticulatedRules,
    HandState,
    UnarticulatedRules,
    rules_for,
)

CUBE = parse_object("cube")


def loc_id(box, face, u, v):
    return next(loc.id for loc in box.locations if (loc.face, loc.u, loc.v) == (face, u, v))


def run(rules, names, state=None):
    state = state or rules.start()
    out = [state]
    for name in names:
        state = rules.step(state, rules.actions.index(name))
        out.append(state)
    return out


def test_start_state():
    rules = ArticulatedRules(CUBE)
    s = rules.start()
    obs = rules.observe(s)
    assert obs.kind == FLAT and obs.contacts == (1, 1) and obs.bent == 0
    assert obs.location == loc_id(CUBE, "+z", 0, 0)
    assert obs.finger_square == loc_id(CUBE, "+z", 1, 0)


def test_face_crossing_worked_by_hand():
    """forward, bend_finger, unbend_palm, forward carries the hand from the top onto +x."""
    rules = ArticulatedRules(CUBE)
    states = run(rules, ["forward", "bend_finger", "unbend_palm", "forward"])
    assert all(s is not None for s in states)
    obs = [rules.observe(s) for s in states]
    assert [o.kind for o in obs] == [FLAT, FINGER_OVER, BENT, PALM_OVER, FLAT]
    assert [o.contacts for o in obs] == [(1, 1), (1, 0), (1, 1), (0, 1), (1, 1)]
    assert [o.bent for o in obs] == [0, 0, 1, 0, 0]
    # palm: (+z,0,0) -> (+z,1,0) -> stays while the finger bends onto (+x,0,1) -> in the air
    # (location = the finger's square) -> onto (+x,0,1), heading down, finger on (+x,0,0).
    assert [o.location for o in obs] == [
        loc_id(CUBE, *sq) for sq in [("+z", 0, 0), ("+z", 1, 0), ("+z", 1, 0), ("+x", 0, 1), ("+x", 0, 1)]
    ]
    assert obs[2].finger_square == loc_id(CUBE, "+x", 0, 1)
    assert obs[4].finger_square == loc_id(CUBE, "+x", 0, 0)
    assert states[4] == HandState(normal=(1, 0, 0), palm=(4, 1, 3), heading=(0, 0, -1))


def test_bend_palm_and_unbend_finger_return_the_way_they_came():
    rules = ArticulatedRules(CUBE)
    states = run(rules, ["forward", "bend_finger", "unbend_palm", "bend_palm", "unbend_finger", "back"])
    assert states[4] == states[2] and states[5] == states[1] and states[6] == states[0]


@pytest.mark.parametrize(
    ("path", "refused"),
    [
        # flat on the top: nothing to bend or unbend; right (towards -y) takes both squares off.
        ([], ["bend_finger", "unbend_finger", "unbend_palm", "bend_palm", "right"]),
        # finger over the edge: forward would take the palm off too; no unbending, no bend_palm.
        (["forward"], ["forward", "unbend_finger", "unbend_palm", "bend_palm"]),
        # bent over the edge: forward and back would push a segment into the cube; no rotation.
        (["forward", "bend_finger"], ["forward", "back", "rotate_cw", "rotate_ccw", "bend_finger", "bend_palm"]),
        # bent at the corner of the top: sliding right takes both segments past the side edge.
        (["forward", "bend_finger"], ["right"]),
        # palm in the air: back takes the finger off too; no rotation about an unsupported palm.
        (["forward", "bend_finger", "unbend_palm"], ["back", "rotate_cw", "rotate_ccw", "bend_finger", "unbend_palm"]),
    ],
)
def test_blocked_moves_leave_the_state_unchanged(path, refused):
    rules = ArticulatedRules(CUBE)
    state = run(rules, path)[-1]
    for name in refused:
        assert rules.step(state, rules.actions.index(name)) is None, name


def test_bent_hand_slides_left_along_the_edge():
    rules = ArticulatedRules(CUBE)
    bent = run(rules, ["forward", "bend_finger", "left"])[-1]
    obs = rules.observe(bent)
    assert obs.kind == BENT
    assert obs.location == loc_id(CUBE, "+z", 1, 1) and obs.finger_square == loc_id(CUBE, "+x", 1, 1)


def test_rotation_turns_about_the_palm_seen_from_outside():
    rules = ArticulatedRules(CUBE)
    s = rules.start()  # on +z heading +x; seen from above, clockwise turns +x into -y
    cw = rules.step(s, act.ROTATE_CW)
    assert cw == HandState(normal=(0, 0, 1), palm=s.palm, heading=(0, -1, 0))
    assert rules.observe(cw).kind == FINGER_OVER  # the finger now sticks out past y = 0
    ccw = rules.step(s, act.ROTATE_CCW)
    assert ccw == HandState(normal=(0, 0, 1), palm=s.palm, heading=(0, 1, 0))
    assert rules.observe(ccw).kind == FLAT


@pytest.mark.parametrize(
    ("spec", "hand", "states", "allowed", "shortest"),
    [
        # Counts from a throwaway prototype of the physical hand: an independent implementation.
        ("cube", "articulated", 192, 768, 8),
        ("cuboid", "articulated", 184, 720, 8),
        # Palm only: every action is always allowed; 4 headings on every square.
        ("cube", "unarticulated", 96, 96 * 6, None),
        ("cuboid", "unarticulated", 88, 88 * 6, None),
    ],
)
def test_state_graph_sizes(spec, hand, states, allowed, shortest):
    table = compile_rules(rules_for(hand, parse_object(spec)))
    assert table.n_states == states
    assert int((table.next != REFUSED).sum()) == allowed
    if shortest is not None:
        assert len(table.shortest_to_goal()) == shortest


@pytest.mark.parametrize("spec", ["cube", "cuboid", "1x1x1", "3x3x3", "4x1x2", "1x3x2"])
@pytest.mark.parametrize("hand", ["articulated", "unarticulated"])
def test_every_reachable_state_is_legal_and_every_move_has_an_inverse(spec, hand):
    box = parse_object(spec)
    rules = rules_for(hand, box)
    table = compile_rules(rules)
    inverse = rules.actions.inverse
    for s, state in enumerate(table.states):
        rules.observe(state)  # raises on an illegal state
        assert (table.next[s] != REFUSED).any(), "a state with no way out"
        for a in range(len(rules.actions)):
            t = table.next[s, a]
            if t != REFUSED:
                assert table.next[t, inverse[a]] == s, (state, rules.actions.names[a])


def test_articulated_state_kinds_on_the_cube():
    table = compile_rules(ArticulatedRules(CUBE))
    # Each of the 24 squares: 2 in-face headings (flat) and 2 headings off the face for each of
    # finger_over, bent and palm_over (a 2x2 face: every square is a corner).
    counts = {k: table.kind.count(k) for k in (FLAT, FINGER_OVER, BENT, PALM_OVER)}
    assert counts == {FLAT: 48, FINGER_OVER: 48, BENT: 48, PALM_OVER: 48}


def test_unarticulated_translation_carries_over_the_edge():
    rules = UnarticulatedRules(CUBE)
    s = rules.start()  # (+z,0,0) heading +x
    s = rules.step(s, act.FORWARD)  # (+z,1,0)
    s = rules.step(s, act.FORWARD)  # over the edge onto +x, now heading down
    assert s == HandState(normal=(1, 0, 0), palm=(4, 1, 3), heading=(0, 0, -1))
    assert rules.observe(s).location == loc_id(CUBE, "+x", 0, 1)
    # Sideways over an edge keeps the heading: right of +x on the top is -y.
    t = rules.step(rules.start(), act.RIGHT)
    assert t == HandState(normal=(0, -1, 0), palm=(1, 0, 3), heading=(1, 0, 0))


def test_unarticulated_observation_has_one_contact_and_no_joint():
    rules = UnarticulatedRules(CUBE)
    obs = rules.observe(rules.start())
    assert obs.bent is None and obs.contacts == (1,) and obs.finger_square is None


def test_bad_hand_and_bad_action():
    with pytest.raises(ValueError, match="unknown hand"):
        rules_for("tentacle", CUBE)
    rules = ArticulatedRules(CUBE)
    with pytest.raises(ValueError, match="out of range"):
        rules.step(rules.start(), 10)
    with pytest.raises(ValueError, match="unknown action"):
        rules.actions.index("jump")
