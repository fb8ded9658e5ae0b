"""The exact discrete rules of docs/model.md: which actions each hand may take, and where they lead.

These rules are the reference world and the oracle the physics world is checked against, so
they are written to be read: a state is a palm square, a heading and a bend, in the doubled
integer coordinates of ``haptics.objects.box``; each action is a few lines of vector arithmetic
followed by one legality check.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

from haptics.objects.box import BadObject, Box, Vec, add, cross, face_name, neg
from haptics.rules import actions as act

FLAT, FINGER_OVER, BENT, PALM_OVER = "flat", "finger_over", "bent", "palm_over"
KINDS: tuple[str, ...] = (FLAT, FINGER_OVER, BENT, PALM_OVER)
"""The four kinds of legal articulated state (docs/model.md section 2); ``palm`` for the palm-only hand."""


@dataclasses.dataclass(frozen=True, order=True)
class HandState:
    """Where the hand is. The finger, when there is one, follows from the palm."""

    normal: Vec
    """Outward normal of the plane the palm lies in (for a bent hand: the palm's face)."""
    palm: Vec
    """Centre of the palm square, doubled coordinates; may lie past a face edge (in the air)."""
    heading: Vec
    """Unit vector from palm towards finger, in the palm's plane."""
    bent: bool = False
    """Whether the finger is bent 90 degrees down, onto the next face."""

    def finger(self) -> Vec:
        """Centre of the finger square: the next square forward, or over the edge and down."""
        if self.bent:
            return add(add(self.palm, self.heading), neg(self.normal))
        return add(self.palm, self.heading, 2)

    def describe(self) -> str:
        bend = " bent" if self.bent else ""
        return f"palm {self.palm} on {face_name(self.normal)} heading {face_name(self.heading)}{bend}"


@dataclasses.dataclass(frozen=True)
class Observation:
    """What a state shows the sensors, and the ground-truth label kept from the learner."""

    bent: int | None
    """1 when the finger is bent; None for a hand without a joint."""
    contacts: tuple[int, ...]
    """Contact bits: (palm, finger), or (palm,) for the palm-only hand."""
    palm_square: int | None
    """Id of the square the palm touches, or None when it is in the air."""
    finger_square: int | None
    """Id of the square the finger touches, or None (also for the palm-only hand)."""
    location: int
    """The agent's location: the square under the palm if it touches, else under the finger."""
    kind: str
    """One of ``KINDS`` (or ``"palm"`` for the palm-only hand)."""


class Rules(Protocol):
    """A hand's discrete rules on one object."""

    obj: Box
    actions: act.ActionSet

    def start(self) -> HandState: ...

    def step(self, state: HandState, action: int) -> HandState | None:
        """The state after ``action``, or None when it is not allowed (the state is kept)."""
        ...

    def observe(self, state: HandState) -> Observation: ...


def _right(state: HandState) -> Vec:
    """The hand's right, seen from outside the palm's surface: heading x normal."""
    return cross(state.heading, state.normal)


def _translation(state: HandState, action: int) -> Vec:
    """The hand-frame direction of a translation, as a unit vector."""
    right = _right(state)
    return {
        act.FORWARD: state.heading,
        act.BACK: neg(state.heading),
        act.RIGHT: right,
        act.LEFT: neg(right),
    }[action]


class ArticulatedRules:
    """The palm/finger hand of docs/model.md sections 2 and 3."""

    actions = act.ARTICULATED

    def __init__(self, obj: Box):
        self.obj = obj

    def start(self) -> HandState:
        """Straight on +z, palm on the square at the smallest x and y, heading +x (on a
        polycube, the first of +x, +y, -x, -y that is a legal state there)."""
        for heading in ((1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)):
            state = HandState(normal=(0, 0, 1), palm=self.obj.start_centre, heading=heading)
            if self.kind(state) is not None:
                return state
        raise BadObject(f"{self.obj.name}: the hand cannot be placed on its start square {self.obj.start_centre}")

    def kind(self, s: HandState) -> str | None:
        """The kind of a state, or None when it is not legal."""
        if self.obj.inside(s.palm) or self.obj.inside(s.finger()):
            return None  # a segment would be inside the object (at a concave edge, say)
        palm_on = self.obj.on_face(s.normal, s.palm)
        if s.bent:
            finger_on = self.obj.on_face(s.heading, s.finger())
            return BENT if palm_on and finger_on else None
        # Straight: palm and finger lie in one plane, so one of them on a face of normal
        # ``s.normal`` puts the hand in that face's plane.
        finger_on = self.obj.on_face(s.normal, s.finger())
        if palm_on and finger_on:
            return FLAT
        if palm_on:
            return FINGER_OVER
        if finger_on:
            return PALM_OVER
        return None

    def step(self, s: HandState, action: int) -> HandState | None:
        kind = self.kind(s)
        if kind is None:
            raise ValueError(f"not a legal state: {s.describe()}")
        new: HandState | None = None
        if action in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
            # A bent hand cannot go forward or back: a segment would enter the object.
            if not (s.bent and action in (act.FORWARD, act.BACK)):
                new = dataclasses.replace(s, palm=add(s.palm, _translation(s, action), 2))
        elif action in (act.ROTATE_CW, act.ROTATE_CCW):
            # Straight; on a box only with the palm on its face (a palm over an edge swings the
            # finger off the face), on a polycube also over a notch if the finger lands on a face.
            if kind in (FLAT, FINGER_OVER, PALM_OVER):
                right = _right(s)
                new = dataclasses.replace(s, heading=right if action == act.ROTATE_CW else neg(right))
        elif action == act.BEND_FINGER:
            if kind == FINGER_OVER:
                new = dataclasses.replace(s, bent=True)
        elif action == act.UNBEND_FINGER:
            if kind == BENT:
                new = dataclasses.replace(s, bent=False)
        elif action == act.UNBEND_PALM:
            if kind == BENT:  # pivot about the finger: palm rises into the finger's plane
                finger = s.finger()
                new = HandState(normal=s.heading, palm=add(finger, s.normal, 2), heading=neg(s.normal))
        elif action == act.BEND_PALM:
            if kind == PALM_OVER:  # pivot about the finger: palm swings down past the edge
                finger = s.finger()
                palm = add(add(finger, neg(s.normal)), neg(s.heading))
                new = HandState(normal=neg(s.heading), palm=palm, heading=s.normal, bent=True)
        else:
            raise ValueError(f"action index {action} out of range 0..{len(self.actions) - 1}")
        if new is None or self.kind(new) is None:
            return None
        return new

    def observe(self, s: HandState) -> Observation:
        kind = self.kind(s)
        if kind is None:
            raise ValueError(f"not a legal state: {s.describe()}")
        palm_on = kind in (FLAT, FINGER_OVER, BENT)
        finger_on = kind in (FLAT, BENT, PALM_OVER)
        palm_loc = self.obj.location_at(s.palm) if palm_on else None
        finger_loc = self.obj.location_at(s.finger()) if finger_on else None
        location = palm_loc if palm_loc is not None else finger_loc
        assert location is not None  # every legal state touches with palm or finger
        return Observation(
            bent=int(s.bent),
            contacts=(int(palm_on), int(finger_on)),
            palm_square=palm_loc,
            finger_square=finger_loc,
            location=location,
            kind=kind,
        )


class UnarticulatedRules:
    """The palm-only hand: a translation over an edge carries it onto the next face."""

    actions = act.UNARTICULATED

    def __init__(self, obj: Box):
        self.obj = obj

    def start(self) -> HandState:
        return HandState(normal=(0, 0, 1), palm=self.obj.start_centre, heading=(1, 0, 0))

    def _wall(self, s: HandState, d: Vec) -> bool:
        """Whether a wall rises beside the palm's square on side ``d`` (a concave edge)."""
        return self.obj.inside(add(s.palm, d, 2)) or self.obj.on_face(neg(d), add(add(s.palm, d), s.normal))

    def step(self, s: HandState, action: int) -> HandState | None:
        if action in (act.ROTATE_CW, act.ROTATE_CCW):
            right = _right(s)
            # In a slot one cell wide (walls on two opposite sides: a polycube's notch) the pad
            # cannot turn: its diagonal is longer than the cell.
            if any(self._wall(s, d) and self._wall(s, neg(d)) for d in (s.heading, right)):
                return None
            return dataclasses.replace(s, heading=right if action == act.ROTATE_CW else neg(right))
        if action not in (act.FORWARD, act.BACK, act.LEFT, act.RIGHT):
            raise ValueError(f"action index {action} out of range 0..{len(self.actions) - 1}")
        d = _translation(s, action)
        ahead = add(s.palm, d, 2)
        if self.obj.on_face(s.normal, ahead):
            return dataclasses.replace(s, palm=ahead)
        if self._wall(s, d):
            return None  # a wall rises ahead (a concave edge): the palm is stopped
        # Over the edge: rotate palm, normal and heading a quarter turn about the edge.
        over = add(add(s.palm, d), neg(s.normal))
        if not self.obj.on_face(d, over):
            return None
        turn = {d: neg(s.normal), neg(d): s.normal}
        return HandState(normal=d, palm=over, heading=turn.get(s.heading, s.heading))

    def observe(self, s: HandState) -> Observation:
        loc = self.obj.location_at(s.palm)
        if loc is None or not self.obj.on_face(s.normal, s.palm):
            raise ValueError(f"not a legal state: {s.describe()}")
        return Observation(bent=None, contacts=(1,), palm_square=loc, finger_square=None, location=loc, kind="palm")


HANDS: dict[str, type[ArticulatedRules] | type[UnarticulatedRules]] = {
    "articulated": ArticulatedRules,
    "unarticulated": UnarticulatedRules,
}
"""Hand names accepted on the command line, and their rules."""


def rules_for(hand: str, obj: Box) -> ArticulatedRules | UnarticulatedRules:
    """The rules of the named hand on ``obj``."""
    if hand not in HANDS:
        raise ValueError(f"unknown hand {hand!r}; hands are {', '.join(HANDS)}")
    return HANDS[hand](obj)


def goal_location(obj: Box) -> int:
    """The RL goal: the -z square at the largest x and y (opposite the start square; on a
    polycube, the lowest such)."""
    loc = obj.location_at(obj.goal_centre)
    assert loc is not None
    return loc
