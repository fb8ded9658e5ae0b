"""The physical worlds: ``haptics.interface.World`` on MuJoCo hands, on boxes and polycubes
(``MuJoCoWorld``) and on curved objects (``CurvedWorld``).

x(t) is built from what the hand feels (docs/model.md sections 4 and 8): the slip event (not
the commanded action), the hinge sensor's bent bit, the touch bits and the landmark patches in
contact. On boxes the reference rules are used for one thing only: to list the states a hand
may be placed in at reset (and the RL goal); they never decide an outcome.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.interface import Percept, Start
from haptics.objects.box import BadObject, Box
from haptics.objects.patches import PatchedMesh
from haptics.physics.hands import Outcome, PhysicalHands, PhysicsConfig, PhysicsStats
from haptics.physics.kinds import physical_hands
from haptics.physics.placement import Placement
from haptics.physics.surface import HEADINGS, SPOTS, SurfaceHands
from haptics.rules import actions as act
from haptics.rules.hands import rules_for
from haptics.rules.table import compile_rules
from haptics.worlds.base import BoxWorld, HandsWorld

FRAMES = ("object", "world")
"""What x(t) is made of: what the hand feels (``object``: the model), or that plus the palm's
world-frame position (``world``: a control that is not object-centred)."""
WORLD_CELLS = 20
"""The world-frame position code: per axis, which of 20 cells (of 5 cm, centred on the
origin: +-0.5 m) the palm's centre is in, one-hot (60 bits)."""
STATE_BITS = 3
"""The state part of x(t) before the landmark bits: bent, palm contact, finger contact (the
palm-only hand: its palm contact alone)."""
PLACE_TRIES = 20
"""Patches tried at a curved object's reset before giving up on a hand that rests nowhere; and
dead ends in a row (placements from which no action was allowed) before giving up on the object."""


FITS_CELLS = 4.0
"""A size, in cells (20 cm across), suggested to a user whose object the palm rests nowhere on."""


class NowhereToRest(BadObject):
    """The hand finds no place on the object where it rests and can act (a user error: another
    scale may do)."""


def nowhere_message(obj: PatchedMesh) -> str:
    """Why a hand cannot be put down on ``obj``, and what would work."""
    cm = " x ".join(f"{5 * e:.3g}" for e in obj.size)
    largest = max(obj.size)
    times = max(2.0, float(np.ceil(FITS_CELLS / largest)))
    scale = "" if obj.cells_per_unit is None else f": --scale {times * obj.cells_per_unit:.3g}"
    return (
        f"the {obj.name} object ({cm} cm): the palm rests on none of its {obj.n_locations} patches (at "
        f"{SPOTS} spots each, {HEADINGS} headings; its pad is 4.5 cm square); a larger size may give it room, e.g. "
        f"{times:g} times as large{scale}"
    )


def world_frame_bits(frame: str) -> int:
    """Entries x(t) gains in ``frame`` (one of ``FRAMES``)."""
    if frame not in FRAMES:
        raise ValueError(f"unknown frame {frame!r}; frames are {', '.join(FRAMES)}")
    return 3 * WORLD_CELLS if frame == "world" else 0


class _Physical:
    """What both physical worlds share: their hands, x(t) from the hands' outcomes, the
    ground-truth locations they measure, the object's pose, and snapshots for checkpoints."""

    hands: PhysicalHands
    frame: str
    _location: np.ndarray
    _n_actions: int
    _input_size: int

    def _physical(self, hands: PhysicalHands, frame: str) -> None:
        self.hands = hands
        self.frame = frame
        self._input_size += world_frame_bits(frame)
        self._location = np.zeros(len(hands.models), dtype=np.int64)

    @property
    def stats(self) -> PhysicsStats:
        return self.hands.stats

    def set_placement(self, placement: Placement) -> None:
        """Stand the object elsewhere (reset the hands afterwards)."""
        self.hands.set_placement(placement)

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> Percept:
        outcomes = self.hands.act(self._checked(actions), active)
        return percept(outcomes, self._n_actions, self._input_size, self._location, self.hands.cell, self.frame)

    def locations(self) -> np.ndarray:
        return self._location.copy()

    def snapshot(self) -> dict[str, np.ndarray]:
        """The world's whole mutable state (for checkpoints): the hands' physics, their
        commanded poses, the object's pose and the ground truth."""
        return {"location": self._location.copy(), **{f"hands_{k}": v for k, v in self.hands.snapshot().items()}}

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        location = np.asarray(snapshot["location"], dtype=np.int64)
        if location.shape != self._location.shape:
            raise ValueError(f"a snapshot of another world: {location.shape[0]} hands, not {self._location.shape[0]}")
        self.hands.restore({k.removeprefix("hands_"): v for k, v in snapshot.items() if k.startswith("hands_")})
        self._location[...] = location


class MuJoCoWorld(_Physical, BoxWorld):
    """A batch of physical hands (palm/finger, or the ``unarticulated`` palm alone) on a box or
    polycube; implements ``haptics.interface.World`` (and ``Snapshots``)."""

    def __init__(
        self,
        obj: Box,
        landmarks: Sequence[np.ndarray],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        frame: str = "object",
        hand: str = "articulated",
    ):
        world_frame_bits(frame)
        rules = compile_rules(rules_for(hand, obj))
        BoxWorld.__init__(self, obj, landmarks, rules, state_bits=STATE_BITS if rules.bent is not None else 1)
        hands = physical_hands(hand)(obj, [lm.tolist() for lm in self._landmarks], config, placement)
        self._physical(hands, frame)

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        which, ids = self._start_states(start, rngs, rows)
        placed = self.hands.place([self.table.states[i] for i in ids], rows=which.tolist())
        for b, i, obs in zip(which, ids, placed, strict=True):
            self._location[b] = obs.location if obs.location is not None else self.table.location[i]


class CurvedWorld(_Physical, HandsWorld):
    """A batch of physical hands on a curved object; implements ``haptics.interface.World``
    (and ``Snapshots``). x(t) is laid out as on the boxes."""

    def __init__(
        self,
        obj: PatchedMesh,
        landmarks: Sequence[np.ndarray],
        config: PhysicsConfig | None = None,
        placement: Placement | None = None,
        frame: str = "object",
    ):
        world_frame_bits(frame)
        HandsWorld.__init__(self, obj, landmarks, act.ARTICULATED.names, STATE_BITS)
        self._physical(SurfaceHands(obj, [lm.tolist() for lm in self._landmarks], config, placement), frame)
        self._dead_ends = np.zeros(self.batch_size, dtype=np.int64)
        """Per hand, placements in a row left without an allowed action."""

    def goal(self) -> int:
        return self.obj.goal

    def reset(
        self, start: Start, rngs: Sequence[np.random.Generator] | None = None, rows: np.ndarray | None = None
    ) -> None:
        """Put hands at their start (see ``haptics.interface.World.reset``). A placement is kept
        only where the palm rests: it touches, it settled within the servos' tracking limits (else
        every action would read as blocked from its first step) and the pad is not wedged in a
        crevice (``SurfaceHands.rests``); otherwise another random patch is tried (counted in
        ``stats.placements_refused``). A hand reset after every action it tried was refused (a
        dead end: the learner puts it elsewhere) is counted there too."""
        which = np.arange(self.batch_size) if rows is None else np.flatnonzero(rows)
        if start == "random" and (rngs is None or len(rngs) != self.batch_size):
            raise ValueError("a random reset needs one generator per hand")
        obj, hands = self.obj, self.hands
        for b in which.tolist():
            tried, allowed = hands.since_placed[b]
            self._dead_ends[b] = self._dead_ends[b] + 1 if tried and not allowed else 0
            if self._dead_ends[b] >= PLACE_TRIES:
                raise NowhereToRest(
                    f"the {obj.name} object: the hand was allowed no action at {PLACE_TRIES} placements in a row; "
                    "try another --scale"
                )
            placed = None
            for attempt in range(PLACE_TRIES):
                if start == "rl" and attempt == 0:
                    patch, angle = obj.start, 0.0
                else:
                    rng = rngs[b] if rngs is not None else np.random.default_rng(attempt)
                    patch, angle = int(rng.integers(obj.n_locations)), float(rng.uniform(0, 2 * np.pi))
                placed = hands.put_down(b, obj.centres[patch], angle)
                if placed is not None:
                    break
                hands.stats.placements_refused += 1
            else:  # a few patches rest, none of those drawn: every patch in turn, in a random order
                rng = rngs[b] if rngs is not None else np.random.default_rng(0)
                found = hands.first_rest(b, rng.permutation(obj.n_locations))
                if found is None:
                    raise NowhereToRest(nowhere_message(obj))
                placed = hands.put_down(b, *found)
                patch = obj.patch_at(found[0])
            self._location[b] = placed.location if placed.location is not None else patch


def percept(
    outcomes: Sequence[Outcome | None],
    n_actions: int,
    input_size: int,
    location: np.ndarray,
    cell: float = 0.05,
    frame: str = "object",
) -> Percept:
    """x(t) from what each physical hand felt; ``location`` is updated in place (ground truth).

    With ``frame="world"`` the last ``3 * WORLD_CELLS`` entries code the palm's world position."""
    allowed = np.zeros(len(outcomes), bool)
    x = np.zeros((len(outcomes), input_size))
    a = n_actions
    for b, out in enumerate(outcomes):
        if out is None or not out.allowed:
            continue
        allowed[b] = True
        if out.slip >= 0:
            x[b, out.slip] = 1.0
        bits = ([] if out.bent is None else [out.bent]) + list(out.contacts)  # the palm-only hand: no bent bit
        x[b, a : a + len(bits)] = bits
        x[b, [a + len(bits) + j for j in out.landmarks]] = 1.0
        if frame == "world":
            cells = np.clip(np.floor(out.palm_position / cell).astype(int) + WORLD_CELLS // 2, 0, WORLD_CELLS - 1)
            x[b, input_size - 3 * WORLD_CELLS + np.arange(3) * WORLD_CELLS + cells] = 1.0
        if out.location is not None:
            location[b] = out.location
    return Percept(allowed=allowed, x=x)
