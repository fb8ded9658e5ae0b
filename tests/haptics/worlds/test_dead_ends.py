"""Dead ends: a hand placed where no action is allowed, or where only its joints can move, is
placed elsewhere, and it is counted.

A fake world (a ring of locations, every action allowed except at trap placements) shows what
an exploration does at a dead end, and another, where a trapped hand's palm swings back and
forth, what it does at a trap; the reference rules show that no box is a trap; the physical
worlds show what they count and refuse."""

import copy

import numpy as np
import pytest

from haptics.interface import SHAPE_ACTIONS, NoActionAllowed, Percept, Surface
from haptics.objects import parse_object
from haptics.physics.surface import SurfaceHands
from haptics.rules import actions as act
from haptics.worlds import CurvedWorld, reference_world
from haptics.worlds.physical import PLACE_TRIES, NowhereToRest
from learning import checkpoint as ckpt
from learning.dead_ends import DeadEnds
from learning.explore import MAX_PLACEMENTS, ExploreConfig, explore, new_state, run, step
from learning.learners import MSOMConfig
from studies.identify import SETS

P = 6  # locations on the ring
NAMES = act.ARTICULATED.names


class RingWorld:
    """Hands on a ring of ``P`` locations; action 0 steps on, 1 steps back, 2 stays. A placement
    listed in ``traps`` (by hand: the indices of its placements, 0 the first) refuses everything."""

    action_names = ("on", "back", "stay")
    input_size = 3 + P

    def __init__(self, batch: int, traps: dict[int, set[int]]):
        self.batch_size = batch
        self.traps = traps
        self.placed = np.zeros(batch, dtype=np.int64)  # placements so far, per hand
        self.trapped = np.zeros(batch, bool)
        self.location = np.zeros(batch, dtype=np.int64)
        self.resets: list[np.ndarray] = []  # the rows of every reset
        ring = np.arange(P)
        d = np.abs(ring[:, None] - ring[None])
        self.surface = Surface(tuple(f"l{i}" for i in ring), np.minimum(d, P - d).astype(float), [ring] * batch)

    def reset(self, start, rngs=None, rows=None):
        rows = np.ones(self.batch_size, bool) if rows is None else np.asarray(rows, bool)
        self.resets.append(rows.copy())
        for b in np.flatnonzero(rows):
            self.location[b] = rngs[b].integers(P)
            self.trapped[b] = int(self.placed[b]) in self.traps.get(int(b), set())
            self.placed[b] += 1

    def step(self, actions, active=None):
        active = np.ones(self.batch_size, bool) if active is None else active
        allowed = active & ~self.trapped
        x = np.zeros((self.batch_size, self.input_size))
        for b in np.flatnonzero(allowed):
            self.location[b] = (self.location[b] + (1, -1, 0)[actions[b]]) % P
            x[b, actions[b]] = 1.0
            x[b, 3 + self.location[b]] = 1.0
        return Percept(allowed=allowed, x=x)

    def locations(self):
        return self.location.copy()

    def goal(self):
        return 0


CONFIG = ExploreConfig(steps=40, window=20, heldout_steps=10, learner=MSOMConfig(side=3))


def made(kind, traps: dict[int, set[int]]):
    """A ``make_world`` for ``explore`` of worlds of ``kind`` with ``traps``, and the worlds it made."""
    worlds = []

    def make(rngs):
        worlds.append(kind(len(rngs), traps))
        return worlds[-1]

    return make, worlds


def test_a_hand_at_a_dead_end_is_placed_elsewhere_and_the_run_goes_on():
    make, worlds = made(RingWorld, {0: {0}})  # hand 0's first placement is a trap
    result = explore(make, [3, 4], CONFIG)
    world = worlds[0]
    # the run's start, then hand 0 alone once it had tried all three actions, then the held-out start
    assert [r.tolist() for r in world.resets] == [[True, True], [True, False], [True, True]]
    assert result.online_trace.tries[0, 0] == 3 + 1  # three refused at the trap, one allowed after
    assert (result.online_trace.tries[1] == 1).all() and (result.online_trace.tries[0, 1:] == 1).all()
    # hand 1 is untouched by hand 0's dead end: the same run as in a world without traps
    clean = explore(lambda rngs: RingWorld(len(rngs), {}), [3, 4], CONFIG)
    np.testing.assert_array_equal(result.online_trace.location[1], clean.online_trace.location[1])
    # and the run is a function of its seeds
    again = explore(make, [3, 4], CONFIG)
    np.testing.assert_array_equal(result.online_trace.location, again.online_trace.location)


def test_a_world_that_allows_nothing_anywhere_ends_the_run_with_a_bounded_error():
    everywhere = {0: set(range(10 * MAX_PLACEMENTS))}
    with pytest.raises(NoActionAllowed, match=f"placed {MAX_PLACEMENTS} times"):
        explore(lambda rngs: RingWorld(len(rngs), everywhere), [0], CONFIG)


class HangWorld(RingWorld):
    """A ring world for the palm/finger hand's ten actions: forward and back step round the
    ring, the palm bends and unbends, everything else is refused. At a trap placement only the
    palm moves. x(t): the action, the palm's bend, the place."""

    action_names = NAMES
    input_size = len(NAMES) + 1 + P

    def __init__(self, batch: int, traps: dict[int, set[int]]):
        super().__init__(batch, traps)
        self.bent = np.zeros(batch, bool)
        self.tried: list[set[tuple[bool, int]]] = [set() for _ in range(batch)]
        """Per hand, the (bent, action) pairs tried since it was last placed."""
        self.tried_at_reset: list[tuple[int, set]] = []

    def reset(self, start, rngs=None, rows=None):
        for b in np.flatnonzero(np.ones(self.batch_size, bool) if rows is None else rows):
            self.tried_at_reset.append((int(b), self.tried[b]))
            self.tried[b], self.bent[b] = set(), False
        super().reset(start, rngs, rows)

    def step(self, actions, active=None):
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        allowed = np.zeros(self.batch_size, bool)
        x = np.zeros((self.batch_size, self.input_size))
        for b in np.flatnonzero(active):
            a = int(actions[b])
            self.tried[b].add((bool(self.bent[b]), a))
            if (a == act.BEND_PALM and not self.bent[b]) or (a == act.UNBEND_PALM and self.bent[b]):
                self.bent[b] = not self.bent[b]
            elif a in (act.FORWARD, act.BACK) and not self.trapped[b]:
                self.location[b] = (self.location[b] + (1 if a == act.FORWARD else -1)) % P
            else:
                continue
            allowed[b] = True
            x[b, a] = 1.0
            x[b, len(NAMES)] = float(self.bent[b])
            x[b, len(NAMES) + 1 + self.location[b]] = 1.0
        return Percept(allowed=allowed, x=x)


HANG = ExploreConfig(steps=200, window=50, heldout_steps=0, learner=MSOMConfig(side=3))


def test_a_hand_only_its_joints_can_move_is_put_elsewhere_once_it_has_tried_everything():
    make, worlds = made(HangWorld, {0: {0}})  # hand 0's first placement is a trap
    explore(make, [3, 4], HANG)
    world = worlds[0]
    # the run's start, then hand 0 alone, once; the other hand and hand 0's next placement go on
    assert [r.tolist() for r in world.resets] == [[True, True], [True, False]]
    hand, tried = world.tried_at_reset[-1]
    # it was put elsewhere only after trying every action both bent and straight
    assert hand == 0 and tried == {(bent, a) for bent in (False, True) for a in range(len(NAMES))}


def test_an_exploration_resumes_in_the_middle_of_a_trap():
    world = HangWorld(1, {0: {0}})
    state = new_state(world, [5], HANG)
    saves = []
    while len(world.resets) == 1:  # until the trapped hand is put elsewhere
        saves.append((copy.deepcopy(ckpt.explore_arrays(state)), copy.deepcopy(world)))  # as written to a file
        step(state, world)
    (arrays, facts), saved_world = saves[-1]  # the step before: everything but one pair remembered
    assert arrays["dead_tried_at"].sum() >= 2 * len(NAMES) - 3
    run(state, world)
    fresh = new_state(HangWorld(1, {0: {0}}), [5], HANG)
    ckpt.restore_explore(fresh, arrays, facts)
    run(fresh, saved_world)
    np.testing.assert_array_equal(fresh.online.location, state.online.location)
    assert [r.tolist() for r in saved_world.resets] == [r.tolist() for r in world.resets]


@pytest.mark.parametrize("name", sorted(set(SETS["distinct"]) | set(SETS["similar"])))
def test_no_box_is_a_trap_by_the_reference_rules(name):
    """From every state of the rules, the joints alone reach a state where a slide or a turn is
    allowed, so a walk on a box is never taken for trapped."""
    world = reference_world(parse_object(name), "articulated", [np.array([], dtype=np.int64)])
    table = world.automaton()
    shape = np.array([n in SHAPE_ACTIONS for n in NAMES])
    for s in range(len(table.next)):
        seen, todo = {s}, [s]
        while todo:
            here = todo.pop()
            for a in np.flatnonzero(shape):
                t = int(table.next[here, a])
                if t >= 0 and t not in seen:
                    seen.add(t)
                    todo.append(t)
        assert (table.next[sorted(seen)][:, ~shape] >= 0).any(), world.surface.names[table.location[s]]


def test_a_walk_on_a_box_is_never_taken_for_trapped():
    world = reference_world(parse_object("T"), "articulated", [np.array([], dtype=np.int64)])
    ends = DeadEnds(NAMES, 1, world.input_size)
    rng = np.random.default_rng(0)
    world.reset("random", [rng])
    on = np.ones(1, bool)
    for _ in range(1000):
        assert not ends.trapped()[0]
        if ends.nothing_allowed()[0]:
            world.reset("random", [rng])
            ends.placed(on)
        free = np.flatnonzero(~ends.tried[0])
        a = np.array([rng.choice(free)])
        percept = world.step(a)
        ends.record(a, percept.allowed, percept.x, on)


@pytest.mark.mujoco
def test_the_physical_hands_count_a_placement_left_with_nothing_allowed(sphere):
    """On a sphere of radius 2 cells every bending is blocked: a hand that tried only those and
    is put down again left a dead end; one that moved did not."""
    hands = SurfaceHands(sphere, [[], []])
    cell = hands.cell
    poses = [hands.pose_at(sphere.centres[p] * cell, 0.0) for p in (3, 30)]
    hands.place_poses(poses, [0, 1])
    assert hands.stats.placements == 2 and hands.stats.placements_refused == 0
    assert all(hands.resting(b) for b in (0, 1)) and all(hands.rests(p) for p in poses)
    for a in (act.BEND_FINGER, act.BEND_PALM):
        out = hands.act(np.array([a, act.FORWARD if a == act.BEND_FINGER else act.ROTATE_CW]))
        assert not out[0].allowed and out[1].allowed
    assert hands.since_placed.tolist() == [[2, 0], [2, 2]]
    hands.place_poses(poses, [0, 1])
    assert hands.stats.placements == 4 and hands.stats.placements_refused == 1
    assert hands.since_placed.tolist() == [[0, 0], [0, 0]]


@pytest.mark.mujoco
def test_a_curved_world_gives_up_on_a_hand_after_dead_ends_in_a_row(sphere):
    world = CurvedWorld(sphere, [np.zeros(0, dtype=np.int64)])
    rngs = [np.random.default_rng(0)]
    world.reset("random", rngs)
    for _ in range(PLACE_TRIES - 1):  # each placement left after a refused bend: a dead end
        assert not world.step(np.array([act.BEND_FINGER])).allowed[0]
        world.reset("random", rngs)
    assert world.stats.placements_refused == PLACE_TRIES - 1
    world.step(np.array([act.BEND_FINGER]))
    with pytest.raises(NowhereToRest, match="no action at 20 placements in a row"):
        world.reset("random", rngs)


def v_block(width: float = 0.6, depth: float = 1.0):
    """A 4 x 3 x 2 cell block with a V-groove along y in its top, ``width`` cells wide at the top
    (narrower than the 0.9-cell palm) and ``depth`` deep; and its two convex halves."""
    import trimesh

    top = 2.0
    profile = [(0, 0), (4, 0), (4, top), (2 + width / 2, top), (2, top - depth), (2 - width / 2, top), (0, top)]
    halves = [[(0, 0), (2, 0), (2, top - depth), (2 - width / 2, top), (0, top)]]
    halves.append([(2, 0), (4, 0), (4, top), (2 + width / 2, top), (2, top - depth)])

    def prism(polygon, caps):
        n = len(polygon)
        v = np.array([(x, y, z) for y in (0.0, 3.0) for x, z in polygon], dtype=np.float64)
        f = [c[::-1] for c in caps] + [tuple(i + n for i in c) for c in caps]
        f += [t for i in range(n) for t in ((i, (i + 1) % n, (i + 1) % n + n), (i, (i + 1) % n + n, i + n))]
        mesh = trimesh.Trimesh(v, np.array(f), process=True)
        trimesh.repair.fix_normals(mesh)
        return mesh

    mesh = prism(profile, [(0, 1, 4), (1, 2, 3), (1, 3, 4), (0, 4, 5), (0, 5, 6)])
    parts = [prism(h, [(0, i, i + 1) for i in range(1, len(h) - 1)]) for h in halves]
    return mesh, [(p.vertices, p.faces) for p in parts]


@pytest.mark.mujoco
def test_a_curved_world_refuses_placements_in_a_groove_narrower_than_the_palm():
    from haptics.objects.patches import PatchedMesh

    mesh, parts = v_block()
    obj = PatchedMesh(mesh, "v-block", parts=parts)
    world = CurvedWorld(obj, [np.zeros(0, dtype=np.int64)])
    hands = world.hands
    # Patches whose middle lies on a wall, in its lower part (at most 0.42 cells wide there: the palm
    # lying on one wall meets the other), away from the block's ends.
    x, y, z = obj.centres.T
    on_wall = np.abs(np.abs(x - 2) - 0.3 * (z - 1)) < 0.01
    in_groove = np.flatnonzero(on_wall & (z > 1.1) & (z < 1.7) & (y > 0.3) & (y < 2.7)).tolist()
    assert len(in_groove) >= 2
    for p in in_groove:  # the palm cannot lie on a wall: the other wall rises through it
        assert not any(hands.rests(hands.pose_at(obj.centres[p] * hands.cell, angle)) for angle in (0.0, 1.5, 3.0))
    rngs = [np.random.default_rng(1)]
    for _ in range(30):
        world.reset("random", rngs)
        pose = hands.poses[0]
        fx, fy, fz = (pose.pos - pose.rot[:, 2] * hands.pad_half) / hands.cell  # the palm's face, settled
        on_a_wall = abs(abs(fx - 2) - 0.3 * (fz - 1)) < 0.05 and 1.1 < fz < 1.7 and 0.3 < fy < 2.7
        assert not on_a_wall and hands.contacts[0, 0] == 1 and hands.resting(0)
    s = world.stats
    assert s.placements_refused > 0 and s.placements == 30 + s.placements_refused


@pytest.mark.mujoco
def test_mesh_info_counts_the_places_a_world_puts_the_palm_down(monkeypatch):
    """``mesh-info``'s resting patches are the world's: the groove's walls (where, by the block's
    geometry, the palm cannot lie) are none of them, and a world that draws no resting patch at
    random puts the hand on one of them rather than give up."""
    from haptics.objects.patches import PatchedMesh
    from haptics.worlds import physical
    from studies.describe import _resting_patches

    mesh, parts = v_block()
    obj = PatchedMesh(mesh, "v-block", parts=parts)
    world = CurvedWorld(obj, [np.zeros(0, dtype=np.int64)])
    hands = world.hands
    found = {p: hands.rest_at(0, p) for p in range(obj.n_locations)}
    resting = [p for p, f in found.items() if f is not None]

    def on_lower_wall(point):  # at most 0.42 cells wide there: the palm on one wall meets the other
        x, y, z = point
        return abs(abs(x - 2) - 0.3 * (z - 1)) < 0.01 and 1.1 < z < 1.7 and 0.3 < y < 2.7

    assert any(on_lower_wall(c) for c in obj.centres)
    assert not any(on_lower_wall(f[0]) for f in found.values() if f is not None)
    assert len(resting) > obj.n_locations // 2
    middles = [p for p in range(obj.n_locations) if hands.rest_at(0, p, spots=1) is not None]
    assert set(middles) <= set(resting) and _resting_patches(obj) == (len(middles), obj.n_locations, True)
    monkeypatch.setattr(physical, "PLACE_TRIES", 1)  # one draw: the groove's walls often fail it
    rngs = [np.random.default_rng(3)]
    for _ in range(20):
        world.reset("random", rngs)
        assert hands.contacts[0, 0] == 1 and hands.resting(0)
    assert world.stats.placements_refused > 0


@pytest.mark.mujoco
def test_mesh_info_and_explore_refuse_an_object_nowhere_to_rest_alike(monkeypatch):
    """With no lift allowed at all, the palm rests nowhere: both say so in the same words, with
    what would work."""
    import trimesh

    from haptics.objects.patches import PatchedMesh
    from haptics.physics import surface
    from haptics.worlds.physical import NowhereToRest
    from studies.describe import _resting_patches

    ball = PatchedMesh(trimesh.creation.icosphere(subdivisions=3, radius=1.0), "ball")  # 13 patches
    monkeypatch.setattr(surface, "MAX_LIFT", 0.0)
    with pytest.raises(NowhereToRest) as described:
        _resting_patches(ball)
    world = CurvedWorld(ball, [np.zeros(0, dtype=np.int64)])
    with pytest.raises(NowhereToRest) as explored:
        world.reset("random", [np.random.default_rng(0)])
    assert str(described.value) == str(explored.value)
    assert "rests on none of its 13 patches (at 5 spots each, 4 headings" in str(explored.value)
    assert "times as large" in str(explored.value)
