"""Agreement of the physical world with the reference rules, pair by pair and along walks."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from haptics.objects.box import Box
from haptics.physics.hands import Outcome, PhysicsConfig
from haptics.physics.kinds import physical_hands
from haptics.rules.hands import rules_for
from haptics.rules.table import REFUSED, TransitionTable, compile_rules


@dataclasses.dataclass(frozen=True)
class Disagreement:
    state: int
    action: str
    expected: dict
    got: dict

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _expected(table: TransitionTable, s: int, a: int) -> dict:
    """What the rules say; with every square a landmark, the landmark bits name the squares touched."""
    t = int(table.next[s, a])
    if t == REFUSED:
        return {"allowed": False, "state": s}
    return {
        "allowed": True,
        "state": t,
        "contacts": [int(x) for x in table.contacts[t]],
        "bent": None if table.bent is None else int(table.bent[t]),
        "slip": table.actions.names[a],
        "landmarks": sorted(int(x) for x in table.touched[t] if x >= 0),
        "location": int(table.location[t]),
    }


def _got(table: TransitionTable, index: dict, out: Outcome) -> dict:
    state = index.get(out.measured, -1)
    if not out.allowed:
        return {"allowed": False, "state": state, "reason": out.reason}
    return {
        "allowed": True,
        "state": state,
        "contacts": list(out.contacts),
        "bent": out.bent,
        "slip": table.actions.names[out.slip] if out.slip >= 0 else "none",
        "landmarks": list(out.landmarks),
        "location": out.location,
    }


@dataclasses.dataclass
class Agreement:
    n: int = 0
    agree: int = 0
    disagreements: list[Disagreement] = dataclasses.field(default_factory=list)

    def add(self, expected: dict, got: dict, s: int, action: str) -> None:
        self.n += 1
        keys = set(expected) - {"reason"}
        if all(expected[k] == got.get(k) for k in keys):
            self.agree += 1
        else:
            self.disagreements.append(Disagreement(s, action, expected, got))

    def as_dict(self) -> dict:
        return {
            "agreement": self.agree / self.n if self.n else None,
            "n": self.n,
            "disagreements": [d.as_dict() for d in self.disagreements],
        }


def check_pairs(obj: Box, config: PhysicsConfig | None = None, progress=None, hand: str = "articulated") -> Agreement:
    """Every (state, action) pair of the ``hand`` reachable from the RL start, each from the
    state's nominal placement (put down and settled once, restored before each action)."""
    table = compile_rules(rules_for(hand, obj))
    index = {st: i for i, st in enumerate(table.states)}
    every = tuple(range(obj.n_locations))  # landmark bit j is square j: the bits name the squares
    hands = physical_hands(hand)(obj, [every] * table.n_states, config)
    hands.place(list(table.states))
    placed = hands.snapshot()
    result = Agreement()
    for a in range(len(table.actions)):
        if a:
            hands.restore(placed)
        outs = hands.act(np.full(table.n_states, a))
        for s, out in enumerate(outs):
            result.add(_expected(table, s, a), _got(table, index, out), s, table.actions.names[a])
        if progress:
            progress(table.n_states)
    return result


def check_walk(
    obj: Box,
    n: int,
    rng: np.random.Generator,
    config: PhysicsConfig | None = None,
    progress=None,
    recorder=None,
    hand: str = "articulated",
) -> Agreement:
    """A walk of the ``hand`` of ``n`` uniformly random actions from the RL start; the rules
    follow the physics.

    ``recorder`` (a ``haptics.recording.Recorder``) records the walk, action by action."""
    table = compile_rules(rules_for(hand, obj))
    index = {st: i for i, st in enumerate(table.states)}
    hands = physical_hands(hand)(obj, [tuple(range(obj.n_locations))], config)
    if recorder is not None:
        recorder.attach_hands(hands, obj, np.arange(obj.n_locations))
    hands.place([table.states[table.start]])
    s = table.start
    result = Agreement()
    for k in range(n):
        a = int(rng.integers(len(table.actions)))
        (out,) = hands.act(np.array([a]))
        expected, got = _expected(table, s, a), _got(table, index, out)
        result.add(expected, got, s, table.actions.names[a])
        if recorder is not None:
            recorder.check_action(k, s, table.actions.names[a], expected, got)
        if got["state"] >= 0:
            s = got["state"]  # follow the physics, so one slip does not fail every later step
        else:
            hands.place([table.states[s]])
        if progress and (k + 1) % 100 == 0:
            progress(100)
    return result


def check_physics(
    obj: Box,
    walk: int,
    seed: int,
    config: PhysicsConfig | None = None,
    progress=None,
    recorder=None,
    hand: str = "articulated",
) -> dict:
    started = time.perf_counter()
    pairs = check_pairs(obj, config, progress, hand)
    t_pairs = time.perf_counter() - started
    rng = np.random.default_rng(seed)
    walked = check_walk(obj, walk, rng, config, progress, recorder, hand) if walk else Agreement()
    return {
        "object": obj.name,
        "hand": hand,
        "pairs": pairs.as_dict(),
        "walk": walked.as_dict(),
        "pairs_wall_s": t_pairs,
        "wall_s": time.perf_counter() - started,
    }
