"""Transition tables: a hand's whole state graph on one object, as arrays.

A table is what the reference rules compile to (and, later, what the physics produces): every
state reachable from the start, the outcome of every action in every state, and what each
state shows the sensors. Worlds built on a table step a whole batch of hands by indexing.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable

import numpy as np

from haptics.objects.box import face_name
from haptics.rules.actions import ActionSet
from haptics.rules.hands import HandState, Rules, goal_location

REFUSED = -1
"""Entry of ``TransitionTable.next`` for an action that is not allowed."""


@dataclasses.dataclass(frozen=True)
class TransitionTable:
    """The state graph of one hand on one object."""

    actions: ActionSet
    next: np.ndarray
    """``[S, A]`` int: the state an action leads to, or ``REFUSED``."""
    bent: np.ndarray | None
    """``[S]`` 0/1 bent bit, or None for a hand without a joint."""
    contacts: np.ndarray
    """``[S, c]`` 0/1 contact bits (palm, finger)."""
    touched: np.ndarray
    """``[S, 2]`` ids of the squares under palm and finger, ``-1`` where a segment is in the air."""
    location: np.ndarray
    """``[S]`` ground-truth location id."""
    kind: tuple[str, ...]
    """Kind of each state (``flat``, ``finger_over``, ``bent``, ``palm_over`` or ``palm``)."""
    states: tuple[HandState, ...]
    """The states themselves, for readable output."""
    start: int
    """Index of the RL start state."""
    goal: int
    """Location id of the RL goal."""
    slip: np.ndarray | None = None
    """``[S, A]`` the slip event each allowed action is felt as (None: the action itself)."""
    provenance: dict | None = None
    """Where a table measured by physics came from (object, parameters, versions)."""

    @property
    def n_states(self) -> int:
        return len(self.states)

    def shortest_to_goal(self) -> list[int]:
        """A shortest list of actions from the start to a state whose location is the goal."""
        parent: dict[int, tuple[int, int]] = {}
        seen = {self.start}
        queue = deque([self.start])
        while queue:
            s = queue.popleft()
            if self.location[s] == self.goal:
                path = []
                while s != self.start:
                    s, a = parent[s]
                    path.append(a)
                return path[::-1]
            for a in range(len(self.actions)):
                t = int(self.next[s, a])
                if t != REFUSED and t not in seen:
                    seen.add(t)
                    parent[t] = (s, a)
                    queue.append(t)
        raise ValueError("the goal cannot be reached from the start")

    def describe_state(self, s: int) -> dict:
        """A JSON-ready description of state ``s``."""
        st = self.states[s]
        palm, finger = (int(x) for x in self.touched[s])
        return {
            "id": s,
            "kind": self.kind[s],
            "face": face_name(st.normal),
            "heading": face_name(st.heading),
            "bent": bool(st.bent),
            "palm": palm if palm >= 0 else None,
            "finger": finger if finger >= 0 else None,
            "location": int(self.location[s]),
        }


PROGRESS_EVERY = 1_000
"""States expanded between two calls of ``compile_rules``'s ``progress``."""


def compile_rules(rules: Rules, progress: Callable[[int], None] | None = None) -> TransitionTable:
    """Breadth-first search of every state reachable from the rules' start; ``progress(n)`` is
    told of every ``PROGRESS_EVERY`` states expanded (a large box has hundreds of thousands)."""
    start = rules.start()
    index = {start: 0}
    order = [start]
    rows: list[list[int]] = []
    i = 0
    while i < len(order):
        row = []
        for a in range(len(rules.actions)):
            t = rules.step(order[i], a)
            if t is None:
                row.append(REFUSED)
                continue
            if t not in index:
                index[t] = len(order)
                order.append(t)
            row.append(index[t])
        rows.append(row)
        i += 1
        if progress is not None and i % PROGRESS_EVERY == 0:
            progress(PROGRESS_EVERY)
    obs = [rules.observe(s) for s in order]
    touched = np.full((len(order), 2), -1, dtype=np.int64)
    for k, o in enumerate(obs):
        touched[k] = [-1 if x is None else x for x in (o.palm_square, o.finger_square)]
    has_joint = obs[0].bent is not None
    return TransitionTable(
        actions=rules.actions,
        next=np.array(rows, dtype=np.int64),
        bent=np.array([o.bent for o in obs], dtype=np.int64) if has_joint else None,
        contacts=np.array([o.contacts for o in obs], dtype=np.int64),
        touched=touched,
        location=np.array([o.location for o in obs], dtype=np.int64),
        kind=tuple(o.kind for o in obs),
        states=tuple(order),
        start=0,
        goal=goal_location(rules.obj),
    )
