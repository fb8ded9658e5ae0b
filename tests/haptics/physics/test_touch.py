"""The palm/finger hand's one controller (``haptics.physics.touch.TouchHands``): what its skin
tells apart, that on a box every motion is the boxes' stiff one, and that it never reads a box."""

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.physics import PhysicalHands, TouchHands
from haptics.physics.scene import CONTACT_DATA
from haptics.rules import ArticulatedRules, compile_rules

pytestmark = pytest.mark.mujoco

CUBE = parse_object("cube")
UP = np.array([[0.0, 0.0, 1.0]])
CENTRE = np.zeros((1, 3))


def _skin(hands: TouchHands, contacts: list[tuple[tuple[float, float, float], tuple[float, float, float]]]):
    """Sensor rows of one step whose skin holds these contacts: (point (m), surface normal)."""
    row = np.zeros((1, 1, hands.models[0].nsensordata))
    for k, (point, normal) in enumerate(contacts):
        base = hands._skin.start + k * CONTACT_DATA
        row[0, 0, base + 1] = 0.3  # a normal force, N
        row[0, 0, base + 4 : base + 7] = point
        row[0, 0, base + 7 : base + 10] = -np.asarray(normal)  # the skin's normals point into the object
    return row


def test_the_skin_tells_the_commanded_face_from_a_curved_surface():
    """Hand-built skin readings under a pad centred at the origin, commanded normal +z."""
    hands = TouchHands(CUBE, [()])
    up, c = (0.0, 0.0, 1.0), 0.02  # the pad's corners lie 2.25 cm out
    tilted = (np.sin(np.radians(10)), 0.0, np.cos(np.radians(10)))
    wall = (-1.0, 0.0, 0.0)
    corners = [((x, y, 0.0), up) for x in (-c, c) for y in (-c, c)]
    cases = {
        "a face under the whole pad": (corners, True, False),
        "an edge under its rim": ([((c, -c, 0.0), up), ((c, c, 0.0), up)], True, False),
        "a corner under its rim": ([((c, c, 0.0), up)], True, False),
        "a convex surface at its centre": ([((0.001, 0.0, 0.0), up)], True, True),
        "a face turned 10 degrees": ([(p, tilted) for p, _ in corners], True, True),
        "a face and a wall beside it": ([*corners, ((c, 0.0, 0.005), wall)], True, False),
        "a wall alone": ([((c, 0.0, 0.005), wall)], False, False),
        "nothing": ([], False, False),
    }
    for name, (contacts, touch, curved) in cases.items():
        felt, other = hands.feels_curve(_skin(hands, contacts), UP, CENTRE)
        assert (bool(felt[0]), bool(other[0])) == (touch, curved), name


def _felt(outs) -> list:
    return [(o.allowed, o.reason, o.slip, o.contacts, o.location) for o in outs]


def test_on_a_box_every_motion_is_the_open_loop_hands_to_the_bit():
    """Every reachable (state, action) pair of a 2x1x1 box, and a walk of 300 random actions of
    4 hands on the cuboid: the controller never feels a curve, and what it does is the stiff
    open-loop hands' (``PhysicalHands``, which read no sensor while they move) to the bit: each
    outcome (allowed, why not, slip event, contacts, square) and the physics state after it."""
    box = parse_object("2x1x1")
    table = compile_rules(ArticulatedRules(box))
    touch = TouchHands(box, [()] * table.n_states)
    stiff = PhysicalHands(box, [()] * table.n_states)
    placed = []
    for hands in (touch, stiff):
        hands.place(list(table.states))
        placed.append(hands.snapshot())
    for a in range(len(table.actions)):
        got = []
        for hands, settled in zip((touch, stiff), placed, strict=True):
            hands.restore(settled)  # each action from every state's settled placement
            got.append((_felt(hands.act(np.full(table.n_states, a))), hands.state.copy()))
        assert got[0][0] == got[1][0], table.actions.names[a]
        assert np.array_equal(got[0][1], got[1][1]), table.actions.names[a]
        assert not touch._curved.any() and not touch._pressing.any(), table.actions.names[a]
    cuboid = parse_object("cuboid")
    table = compile_rules(ArticulatedRules(cuboid))
    rng = np.random.default_rng(2)
    states = [table.states[int(s)] for s in rng.integers(table.n_states, size=4)]
    actions = rng.integers(10, size=(300, 4))
    walks = []
    for kind in (TouchHands, PhysicalHands):
        hands = kind(cuboid, [()] * 4)
        hands.place(states)
        walks.append(([_felt(hands.act(a)) for a in actions], hands.state.copy()))
    assert walks[0][0] == walks[1][0] and np.array_equal(walks[0][1], walks[1][1])


class _Forbidden:
    """Stands in for the object: any use of it fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"the controller read the object ({name})")


def test_the_controller_never_reads_the_box(monkeypatch):
    """Once put down, the hands run with the object made to raise on any use and the observers'
    label of the square under the palm switched off: 150 random actions of 3 hands feel what
    they feel beside the object (allowed, why not, slip event, contacts) and end in the same
    physics state to the bit."""
    table = compile_rules(ArticulatedRules(CUBE))
    rng = np.random.default_rng(4)
    states = [table.states[int(s)] for s in rng.integers(table.n_states, size=3)]
    actions = rng.integers(10, size=(150, 3))
    runs = []
    for blind in (False, True):
        hands = TouchHands(CUBE, [()] * 3)
        hands.place(states)
        if blind:
            hands.obj = _Forbidden()
            monkeypatch.setattr(hands, "_square_at", lambda point: None)
        felt = [[(o.allowed, o.reason, o.slip, o.contacts) for o in hands.act(a)] for a in actions]
        runs.append((felt, hands.state.copy()))
    assert runs[0][0] == runs[1][0]
    assert np.array_equal(runs[0][1], runs[1][1])
    assert sum(f[0] for step in runs[0][0] for f in step) > 50  # the hands moved
