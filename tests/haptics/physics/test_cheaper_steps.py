"""The cheaper physics options (the object's boxes as box geoms, holds that end once the hand has
settled, a curved object's primitive parts as MuJoCo's primitives) against the physics without
them: the same hand, action for action (both box options are off by default, for what long
walks showed: docs/decisions.md)."""

import dataclasses
import itertools

import mujoco
import numpy as np
import pytest
import trimesh

from haptics.objects import parse_object
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube
from haptics.physics import PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.physics.scene import build_model
from haptics.rules import rules_for
from haptics.worlds import CurvedWorld

pytestmark = pytest.mark.mujoco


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


def box_geoms() -> PhysicsConfig:
    """The object as the fewest box geoms (off by default: ``SceneConfig.box_geoms``)."""
    now = PhysicsConfig()
    return dataclasses.replace(now, scene=dataclasses.replace(now.scene, box_geoms=True))


def colliding(m) -> list[str]:
    return [m.geom(g).name for g in range(m.ngeom) if m.geom_contype[g] and not m.geom(g).name.startswith("hand/")]


def test_the_object_collides_as_its_boxes_and_is_drawn_as_its_mesh():
    m = build_model(parse_object("U"), [], box_geoms().scene)
    assert colliding(m) == ["object_part0", "object_part1", "object_part2"]
    assert m.geom_contype[m.geom("object").id] == 0  # drawn only
    # by default: the U as one box per cell (its 5), the cube as its mesh
    assert colliding(build_model(parse_object("U"), [], PhysicsConfig().scene)) == [f"object_part{i}" for i in range(5)]
    assert colliding(build_model(parse_object("cube"), [], PhysicsConfig().scene)) == ["object"]


@pytest.mark.parametrize(("name", "hand"), [("cuboid", "articulated"), ("L", "articulated"), ("T", "unarticulated")])
def test_a_walk_feels_the_same_as_before_the_cheaper_steps(name, hand):
    """Every outcome of a short random walk (allowed or why not, slip event, bent bit, touch bits,
    landmarks, square, measured state) with the object as box geoms is the one its mesh (or its
    cells) gives (over 10 000-action walks the palm's touch dropped in 1 action of 10 000 on the L
    and the 4x3x2: why the option is off)."""
    obj = parse_object(name)
    rules = rules_for(hand, obj)
    landmarks = [tuple(range(0, obj.n_locations, 3))] * 4
    walks = []
    for config in (PhysicsConfig().uncut(), box_geoms()):
        hands = physical_hands(hand)(obj, landmarks, config=config, threads=1)
        hands.place([rules.start()] * 4)
        rng = np.random.default_rng(7)
        felt, ran = [], []
        for _ in range(60):
            out = hands.act(rng.integers(len(rules.actions), size=4))
            felt.append([(o.reason, o.slip, o.bent, o.contacts, o.landmarks, o.location, o.measured) for o in out])
            ran.append(hands.ran.copy())
        walks.append((felt, np.array(ran)))
    (felt0, ran0), (felt1, ran1) = walks
    assert felt1 == felt0
    for ran in (ran0, ran1):  # blocked hands stop early, the rest hold their full length
        assert set(np.unique(ran)) <= {hands._n_early, hands.n_steps}


def early() -> PhysicsConfig:
    """Settled holds ending at 0.02 s (off by default: ``MotionConfig.hold_min``)."""
    now = PhysicsConfig()
    return dataclasses.replace(now, motion=dataclasses.replace(now.motion, hold_min=0.02))


def test_a_settled_hold_ends_early_and_reads_its_last_steps():
    obj = parse_object("cube")
    rules = rules_for("articulated", obj)
    hands = physical_hands("articulated")(obj, [()], config=early(), threads=1)
    assert hands._n_settle < hands.n_steps
    hands.place([rules.start()])
    (out,) = hands.act(np.array([0]))  # forward, on the top face
    assert out.reason == "moved" and hands.ran[0] == hands._n_settle < hands.n_steps
    sensors = hands.readings[1]
    assert np.isnan(sensors[0, hands._n_settle :]).all() and np.isfinite(sensors[0, : hands._n_settle]).all()
    np.testing.assert_array_equal(
        hands.last_readings(np.array([0]), 5)[0], sensors[0, hands._n_settle - 5 : hands._n_settle]
    )


def test_a_sphere_collides_as_a_sphere_geom_and_feels_as_its_mesh():
    """The tests' sphere (radius 2 cells) as MuJoCo's sphere against the same sphere as a mesh
    geom (``primitives=False``, holds unchanged): every percept of a random walk is the same."""
    obj = PatchedMesh(trimesh.creation.icosphere(subdivisions=4, radius=2.0), "sphere")
    now = PhysicsConfig()
    as_mesh = dataclasses.replace(now, scene=dataclasses.replace(now.scene, primitives=False))
    batch, actions = 4, 30
    percepts = []
    for config in (as_mesh, now):
        world = CurvedWorld(obj, [np.zeros(0, dtype=np.int64)] * batch, config)
        m = world.hands.models[0]
        kinds = [int(m.geom_type[g]) for g in world.hands._object_geoms]
        assert kinds == [int(mujoco.mjtGeom.mjGEOM_MESH if config is as_mesh else mujoco.mjtGeom.mjGEOM_SPHERE)]
        world.reset("random", [np.random.default_rng([0, b]) for b in range(batch)])
        rng = np.random.default_rng(0)
        seen = []
        for _ in range(actions):
            p = world.step(rng.integers(len(world.action_names), size=batch))
            seen.append(np.concatenate([p.allowed[:, None], np.asarray(p.x)], axis=1))
        percepts.append(np.array(seen))
    assert percepts[0].shape == (actions, batch, percepts[0].shape[2])
    assert percepts[0][..., 0].mean() > 0.2  # the walk moves: the comparison is not of refusals
    np.testing.assert_array_equal(percepts[0], percepts[1])
