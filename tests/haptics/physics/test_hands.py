"""The MuJoCo hand against the reference rules, and its failure modes."""

import mujoco
import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.physics import HandTooLarge, PhysicalHands, PhysicsConfig, TouchHands
from haptics.physics.check import check_pairs, check_walk
from haptics.physics.scene import HAND_XML, BadScene, SceneConfig, build_model
from haptics.rules import ArticulatedRules
from haptics.rules import actions as act
from haptics.rules.table import compile_rules

pytestmark = pytest.mark.mujoco

AGREEMENT = 0.995
"""The issue's bar for physics against the rules over all reachable state-action pairs."""

CUBE = parse_object("cube")


def warnings(d: mujoco.MjData) -> dict[str, int]:
    """Every MuJoCo warning raised so far, by name."""
    kinds = [(name, w) for name, w in mujoco.mjtWarning.__members__.items() if name != "mjNWARNING"]
    return {name: d.warning[w].number for name, w in kinds if d.warning[w].number}


def test_the_hand_model_compiles_alone_and_steps_without_warnings():
    m = mujoco.MjModel.from_xml_path(str(HAND_XML))
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=500)
    assert warnings(d) == {}
    assert {m.actuator(i).name for i in range(m.nu)} == {"x", "y", "z", "rx", "ry", "rz", "bend"}
    assert all(m.actuator_ctrllimited[i] for i in range(m.nu)), "every actuator needs a control range"


@pytest.mark.parametrize(
    ("spec", "landmarks"), [("cube", []), ("cuboid", [0, 5, 21]), ("3x3x3", list(range(54))), ("1x1x1", [2])]
)
def test_every_scene_compiles_and_a_walk_raises_no_warning(spec, landmarks):
    box = parse_object(spec)
    hands = PhysicalHands(box, [landmarks])
    hands.place([ArticulatedRules(box).start()])
    rng = np.random.default_rng(0)
    for _ in range(150):
        hands.act(rng.integers(10, size=1))
    assert all(warnings(d) == {} for d in hands._rollout_data)
    assert hands.stats.faults == 0
    m = build_model(box, landmarks, SceneConfig())
    assert m.ngeom == 1 + 2 + len(landmarks)  # object, two pads, patches


def test_agreement_over_every_reachable_pair():
    """On the cuboid (the cube's pairs are checked, three runs each, by its physics table in
    test_compile.py, which must equal the rules)."""
    result = check_pairs(parse_object("cuboid"))
    assert result.n == 1840
    assert result.agree / result.n >= AGREEMENT, result.disagreements[:5]


def test_agreement_along_a_random_walk():
    result = check_walk(parse_object("cuboid"), 600, np.random.default_rng(1))
    assert result.agree / result.n >= AGREEMENT, result.disagreements[:5]


def start_hand(path=()):
    rules = ArticulatedRules(CUBE)
    state = rules.start()
    for name in path:
        state = rules.step(state, rules.actions.index(name))
    hands = PhysicalHands(CUBE, [()])
    hands.place([state])
    return hands, state


def test_a_blocked_bend_finger_is_undone():
    hands, state = start_hand()  # flat on the top: bending would push the finger into the cube
    before = hands.state.copy()
    (out,) = hands.act(np.array([act.BEND_FINGER]))
    assert not out.allowed and out.reason == "blocked"
    np.testing.assert_array_equal(hands.state, before)
    assert out.measured == state
    (again,) = hands.act(np.array([act.FORWARD]))  # and the hand carries on from there
    assert again.allowed and again.slip == act.FORWARD


def test_a_lost_contact_is_undone_and_the_hand_is_where_it_was():
    hands, state = start_hand(["forward"])  # finger over the edge; forward takes the palm off too
    before = hands.state.copy()
    (out,) = hands.act(np.array([act.FORWARD]))
    assert not out.allowed and out.reason == "lost_contact"
    np.testing.assert_array_equal(hands.state, before)
    assert hands._observe(0).measured == state
    assert hands._observe(0).contacts == (1, 0)


def test_a_physics_blow_up_is_caught_counted_and_undone():
    hands, _ = start_hand()
    good = hands.state.copy()
    hands.state[0, 1 + hands.models[0].nq : 1 + hands.models[0].nq + 3] = 1e12  # absurd qvel
    (out,) = hands.act(np.array([act.FORWARD]))
    assert not out.allowed and out.reason == "fault"
    assert hands.stats.faults == 1
    np.testing.assert_array_equal(hands.state, good)  # back to the last state the sensors vouched for
    (after,) = hands.act(np.array([act.FORWARD]))
    assert after.allowed


def test_contact_point_gives_the_ground_truth_square():
    hands, state = start_hand(["forward", "bend_finger", "unbend_palm"])  # palm in the air
    obs = hands._observe(0)
    rules = ArticulatedRules(CUBE)
    assert obs.contacts == (0, 1)
    assert obs.location == rules.observe(state).location == rules.observe(state).finger_square


def test_cells_smaller_than_the_hand_are_refused():
    with pytest.raises(HandTooLarge, match="too small"):
        PhysicalHands(CUBE, [()], PhysicsConfig(scene=SceneConfig(cell=0.04)))


def test_bad_landmarks_in_a_scene():
    with pytest.raises(BadScene, match="distinct"):
        build_model(CUBE, [3, 3], SceneConfig())


def _walk(hands: PhysicalHands, states, actions: np.ndarray) -> tuple[np.ndarray, list]:
    hands.place(states)
    felt = []
    for a in actions:
        felt.append([(o.allowed, o.reason, o.slip, o.contacts, o.location) for o in hands.act(a)])
    return hands.state.copy(), felt


@pytest.mark.parametrize("kind", [PhysicalHands, TouchHands])
def test_threads_and_batch_mates_change_no_bit_of_a_hands_physics(kind):
    """Each motion starts cold from its own hand's state: two threads give the one thread's
    states to the bit, and a hand alone moves exactly as it does beside three others (the
    open-loop hands and the controller that reads its skin along the way)."""
    table = compile_rules(ArticulatedRules(CUBE))
    rng = np.random.default_rng(3)
    states = [table.states[int(s)] for s in rng.integers(table.n_states, size=4)]
    actions = rng.integers(10, size=(25, 4))
    one, felt_one = _walk(kind(CUBE, [()] * 4, threads=1), states, actions)
    two, felt_two = _walk(kind(CUBE, [()] * 4, threads=2), states, actions)
    assert np.array_equal(one, two) and felt_one == felt_two
    alone, felt_alone = _walk(kind(CUBE, [()], threads=1), states[2:3], actions[:, 2:3])
    assert np.array_equal(alone[0], one[2]) and [f[0] for f in felt_alone] == [f[2] for f in felt_one]


def test_placed_hands_touch_firmly_where_the_rules_say_they_touch():
    """Issue 18's firm contact: every state of the cube put down nominally and twice perturbed
    (as a physics-checked table does) feels exactly the rules' touch bits, and every pad that
    touches presses with at least 3 times the touch threshold."""
    table = compile_rules(ArticulatedRules(CUBE))
    hands = PhysicalHands(CUBE, [()] * table.n_states)
    rng = np.random.default_rng(0)
    threshold = hands.config.motion.touch_threshold
    for jitter in (None, rng, rng):
        felt = hands.place(list(table.states), jitter=jitter)
        assert [o.contacts for o in felt] == [tuple(int(x) for x in c) for c in table.contacts]
        touching = table.contacts.astype(bool)
        assert hands.touch_placed[touching].min() >= 3 * threshold
        assert hands.touch_placed[~touching].max() < threshold
