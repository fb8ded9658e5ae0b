"""The cheaper physics (the object's boxes as box geoms, holds that end once the hand has
settled) against the physics before it: the same hand, action for action."""

import dataclasses
import itertools

import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.objects.polycube import Polycube
from haptics.physics import PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.physics.scene import build_model
from haptics.rules import rules_for

pytestmark = pytest.mark.mujoco


def before() -> PhysicsConfig:
    """The physics before its cheaper steps: the object as its mesh (a polycube one box per
    cell), every hold its full length."""
    now = PhysicsConfig()
    return dataclasses.replace(
        now,
        scene=dataclasses.replace(now.scene, primitives=False),
        motion=dataclasses.replace(now.motion, hold_min=now.motion.hold_time),
    )


def cells_of(boxes) -> list[tuple[int, int, int]]:
    return [c for low, high in boxes for c in itertools.product(*(range(a, b) for a, b in zip(low, high, strict=True)))]


@pytest.mark.parametrize(("name", "fewest"), [("cube", 1), ("cuboid", 1), ("L", 2), ("T", 2), ("U", 3), ("stairs", 3)])
def test_an_object_is_partitioned_into_the_fewest_boxes(name, fewest):
    obj = parse_object(name)
    boxes = obj.boxes()
    covered = cells_of(boxes)
    want = sorted(obj.cells) if isinstance(obj, Polycube) else sorted(itertools.product(*map(range, obj.size)))
    assert sorted(covered) == want  # every cell once: no gap, no overlap
    assert len(boxes) == fewest  # counted by hand


def test_a_cube_missing_one_corner_takes_three_boxes():
    cells = set(itertools.product(range(2), range(2), range(2))) - {(1, 1, 1)}
    boxes = Polycube(cells).boxes()
    assert sorted(cells_of(boxes)) == sorted(cells) and len(boxes) == 3


def test_the_object_collides_as_its_boxes_and_is_drawn_as_its_mesh():
    m = build_model(parse_object("U"), [], PhysicsConfig().scene)
    colliding = [m.geom(g).name for g in range(m.ngeom) if m.geom_contype[g] and not m.geom(g).name.startswith("hand/")]
    assert colliding == ["object_part0", "object_part1", "object_part2"]
    assert m.geom_contype[m.geom("object").id] == 0  # drawn only


@pytest.mark.parametrize(("name", "hand"), [("cuboid", "articulated"), ("L", "articulated"), ("T", "unarticulated")])
def test_a_walk_feels_the_same_as_before_the_cheaper_steps(name, hand):
    """Every outcome of a random walk (allowed or why not, slip event, bent bit, touch bits,
    landmarks, square, measured state) is the one the physics before the change gives."""
    obj = parse_object(name)
    rules = rules_for(hand, obj)
    landmarks = [tuple(range(0, obj.n_locations, 3))] * 4
    walks = []
    for config in (before(), PhysicsConfig()):
        hands = physical_hands(hand)(obj, landmarks, config=config, threads=1)
        hands.place([rules.start()] * 4)
        rng = np.random.default_rng(7)
        felt, ran = [], []
        for _ in range(60):
            out = hands.act(rng.integers(len(rules.actions), size=4))
            felt.append([(o.reason, o.slip, o.bent, o.contacts, o.landmarks, o.location, o.measured) for o in out])
            ran.append(hands.ran.copy())
        walks.append((felt, np.array(ran), hands.stats.physics_steps))
    (felt0, ran0, steps0), (felt1, ran1, steps1) = walks
    assert felt1 == felt0
    assert set(np.unique(ran0)) <= {hands._n_early, hands.n_steps}  # before: blocked hands stop, the rest hold
    assert set(np.unique(ran1)) <= {hands._n_early, hands._n_settle, hands.n_steps}
    assert (ran1 == hands._n_settle).any() and steps1 < steps0  # now settled holds end early: fewer steps


def test_a_settled_hold_ends_early_and_reads_its_last_steps():
    obj = parse_object("cube")
    rules = rules_for("articulated", obj)
    hands = physical_hands("articulated")(obj, [()], threads=1)
    hands.place([rules.start()])
    (out,) = hands.act(np.array([0]))  # forward, on the top face
    assert out.reason == "moved" and hands.ran[0] == hands._n_settle < hands.n_steps
    sensors = hands.readings[1]
    assert np.isnan(sensors[0, hands._n_settle :]).all() and np.isfinite(sensors[0, : hands._n_settle]).all()
    np.testing.assert_array_equal(
        hands.last_readings(np.array([0]), 5)[0], sensors[0, hands._n_settle - 5 : hands._n_settle]
    )
