"""The physical palm-only hand: the scene without the finger, the edge-rolling reflex from the
skin, its slip signature, its tables and its world, each against the palm-only rules."""

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.objects.polycube import Polycube
from haptics.physics import SlipConfig, check_pairs, check_walk
from haptics.physics.compile import BadTable, compile_physics, load_table, save_table
from haptics.physics.palm import PalmHands
from haptics.physics.scene import CONTACT_DATA, PALM_SKIN_CONTACTS, SceneConfig, build_model
from haptics.physics.slip import NONE, SlipFeatures, classify_palm
from haptics.rules import actions as act
from haptics.rules.hands import UnarticulatedRules
from haptics.rules.table import compile_rules

pytestmark = pytest.mark.mujoco

CUBE = parse_object("cube")
CUBOID = parse_object("cuboid")


def test_the_palm_only_scene_is_the_hand_without_its_finger():
    m = build_model(CUBE, [], SceneConfig(), finger=False)
    names = lambda kind, n: {getattr(m, kind)(i).name for i in range(n)}  # noqa: E731
    assert not any("finger" in name or "bend" in name for name in names("body", m.nbody) | names("geom", m.ngeom))
    assert names("actuator", m.nu) == {f"hand/{axis}" for axis in ("x", "y", "z", "rx", "ry", "rz")}
    assert "hand/finger_touch" not in names("sensor", m.nsensor) and "hand/palm_contact" in names("sensor", m.nsensor)
    assert m.njnt == 1  # the palm's free joint, no hinge
    assert m.sensor_dim[m.sensor("hand/palm_contact").id] == PALM_SKIN_CONTACTS * CONTACT_DATA


def test_the_palm_alone_agrees_with_its_rules_on_every_pair():
    """The cuboid here; the cube's pairs in the table test below (twice, one start jittered)."""
    result = check_pairs(CUBOID, hand="unarticulated")
    assert result.n == compile_rules(UnarticulatedRules(CUBOID)).n_states * 6
    assert result.agree == result.n, result.disagreements[:3]


def test_the_palm_alone_agrees_along_a_walk():
    result = check_walk(CUBOID, 300, np.random.default_rng(3), hand="unarticulated")
    assert result.agree == result.n == 300, result.disagreements[:3]


def test_it_rolls_exactly_where_the_rules_carry_the_palm_over_an_edge():
    """The reflex reads the skin; the rules say where a translation leaves the face. They agree
    pair by pair, and each roll is felt as a translation with a quarter-turn pitch or roll."""
    rules = compile_rules(UnarticulatedRules(CUBOID))
    hands = PalmHands(CUBOID, [()] * rules.n_states)
    for a in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
        hands.place(list(rules.states))
        outs = hands.act(np.full(rules.n_states, a))
        over = np.array(
            [rules.states[int(t)].normal != s.normal for s, t in zip(rules.states, rules.next[:, a], strict=True)]
        )
        np.testing.assert_array_equal(hands.rolled, over)
        assert all(o.allowed and o.slip == a for o in outs)
        assert 0 < over.sum() < rules.n_states


def _skin(points_ahead: list[float], cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Sensor rows of one step whose skin holds contacts at these distances (m) ahead of the pad's
    commanded centre (half a cell forward of an anchor at the origin), and the anchor's pose."""
    hands = PalmHands(CUBE, [()])
    row = np.zeros((1, 1, hands.models[0].nsensordata))
    for k, ahead in enumerate(points_ahead):
        base = hands._skin.start + k * CONTACT_DATA
        row[0, 0, base + 1] = 0.3  # a normal force
        row[0, 0, base + 4 : base + 7] = (cell / 2 + ahead, 0.01 * (-1) ** k, -0.002)
    return hands, row


def test_the_skin_feels_an_edge_when_no_contact_reaches_ahead_of_the_pads_centre():
    cell = SceneConfig().cell
    anchor = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    forward = np.array([[1.0, 0.0, 0.0]])
    straddling = [-0.0225, -0.0225, -0.01, -0.01, 0.02, 0.02]  # a pad over the seam of two boxes: 4 behind, 2 ahead
    cases = (([-0.0225, 0.0225], False), ([-0.0225, 0.0009], True), ([], False), (straddling, False))
    for ahead, edge in cases:
        hands, row = _skin(ahead, cell)
        assert hands.edge_ahead(row, anchor, forward)[0] == edge, ahead
    # The anchor turned a quarter turn clockwise about its normal: its left is the world's +x,
    # so the face's skin lies under a pad that moved left, and not under one that moved forward.
    hands, row = _skin([-0.0225, 0.0225], cell)
    turned = np.array([[0.0, 0.0, 0.0, np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5)]])
    assert not hands.edge_ahead(row, turned, np.array([[0.0, 1.0, 0.0]]))[0]
    assert hands.edge_ahead(row, turned, forward)[0]


def test_the_palm_only_slip_signatures():
    def features(travel, turn):
        return SlipFeatures(np.array(travel), np.array(turn), np.zeros(2), 0.0, True, False)

    q = np.pi / 2
    assert classify_palm(features([1.0, 0.0], [0.0, 0.0, 0.0])) == act.FORWARD
    assert classify_palm(features([1.06, 0.0], [0.0, q, 0.0])) == act.FORWARD  # over the edge ahead
    assert classify_palm(features([0.0, 1.06], [-q, 0.0, 0.0])) == act.LEFT
    assert classify_palm(features([0.0, -1.06], [q, 0.0, 0.0])) == act.RIGHT
    assert classify_palm(features([-1.06, 0.0], [0.0, -q, 0.0])) == act.BACK
    assert classify_palm(features([1.06, 0.0], [0.0, -q, 0.0])) == NONE  # pitched the wrong way
    assert classify_palm(features([0.0, 0.0], [0.0, 0.0, -q])) == act.ROTATE_CW
    assert classify_palm(features([0.0, 0.0], [0.0, 0.0, q])) == act.ROTATE_CCW
    assert classify_palm(features([1.0, 0.0], [0.0, 0.0, q])) == NONE
    lost = SlipFeatures(np.array([1.0, 0.0]), np.zeros(3), np.zeros(2), 0.0, False, False)
    assert classify_palm(lost, SlipConfig()) == NONE


def test_in_a_slot_one_cell_wide_the_palm_cannot_turn_and_the_rules_say_so():
    """A U: the pad's diagonal (6.4 cm) does not fit between walls 5 cm apart."""
    u = Polycube([(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (2, 0, 1)], name="U")
    rules = UnarticulatedRules(u)
    slot = rules.start().__class__(normal=(0, 0, 1), palm=(3, 1, 2), heading=(1, 0, 0))
    assert rules.step(slot, act.ROTATE_CW) is None and rules.step(slot, act.ROTATE_CCW) is None
    beside_one_wall = slot.__class__(normal=(0, 0, 1), palm=(3, 1, 2), heading=(0, 1, 0))
    assert rules.step(beside_one_wall, act.FORWARD) is not None  # along the slot, out over the edge
    result = check_pairs(u, hand="unarticulated")
    assert result.agree == result.n, result.disagreements[:3]


def test_the_palm_only_table_is_its_rules_and_loads_only_as_the_palm_only_hands(tmp_path):
    table, report = compile_physics(CUBE, runs=2, hand="unarticulated")
    rules = compile_rules(UnarticulatedRules(CUBE))
    assert report["flagged"] == 0 and table.bent is None
    for name in ("next", "contacts", "location"):
        np.testing.assert_array_equal(getattr(table, name), getattr(rules, name))
    allowed = rules.next >= 0
    np.testing.assert_array_equal(table.slip[allowed], np.nonzero(allowed)[1])
    path = save_table(table, report, tmp_path / "palm.json")
    loaded, _ = load_table(path, CUBE, hand="unarticulated")
    np.testing.assert_array_equal(loaded.next, table.next)
    assert loaded.bent is None
    with pytest.raises(BadTable, match="unarticulated hand\\), not the 2x2x2 object with the articulated hand"):
        load_table(path, CUBE)
