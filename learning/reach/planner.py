"""Planning on the learned graph (the ``plan`` mode of goal-oriented learning).

Stage 1 is Algorithm 1's: exploration from the RL start trains the learner, and the run notes
the step of the walk at which each epoch's goal was felt (the reward, which the hand receives).
At the freeze the learner fits its automaton to the whole of stage 1 and the planner reads it:

- each learned state's goal rate ``r(c)``: the share of the walk's steps in state ``c`` at which
  the goal was felt;
- the expected attempts to the goal, by value iteration on the learned transitions:
  ``V(c) = (1 - r(c)) min_a Q(a, c)`` with ``Q(a, c) = 1 + sum_c' T[a, c, c'] V(c')``, where an
  action never seen allowed from ``c`` costs its attempt and leaves the hand where it is
  (``1 + V(c)``); values are capped at the epoch's attempt limit.

Stage 2 then acts without learning: at each attempt the action with the fewest expected attempts
under the learner's belief (``pattern @ Q``; at the RL start, before the first move, the mean
over the stage-1 epochs that began with that action), among those not refused since the last move;
ties are broken by the run's uniform draws. It needs a learner with an automaton: the clone HMM
or the folding learner. The felt event of an action is taken as its effect, which holds on the
reference rules and the boxes' tables (docs/model.md section 4). Its stage-2 step is
``learning.reach.stage2.plan_step``."""

from __future__ import annotations

import numpy as np


def values(T: np.ndarray, goal_rate: np.ndarray, cap: float) -> np.ndarray:
    """``Q[a, c]``, the expected attempts to the goal after trying action ``a`` in state ``c``,
    from the transitions ``T[a, c, c']`` (rows that sum to 0: never seen allowed)."""
    known = T.sum(axis=2) > 0
    v = np.full(T.shape[1], float(cap))
    for _ in range(int(cap) + 1):
        q = np.minimum(cap, 1.0 + np.where(known, T @ v, v))
        new = (1.0 - goal_rate) * q.min(axis=0)
        if np.allclose(new, v):
            break
        v = new
    return q


def plan_tables(
    learner, goal_steps: np.ndarray, first_steps: np.ndarray, n_actions: int, cap: float
) -> tuple[np.ndarray, np.ndarray]:
    """``([B, A, n], [B, A])``: for each hand and action, the expected attempts to the goal from
    each unit, and from the RL start before the first move. The learner refits on all it has
    felt first. ``goal_steps[b]`` lists the steps of hand ``b``'s walk at which the goal was
    felt, ``first_steps[b]`` those of each epoch's first move (-1 pads both)."""
    if not callable(getattr(learner, "walk_states", None)):
        raise TypeError(f"the planner needs a learner with an automaton (clone or fold), not {type(learner).__name__}")
    tables = np.full((learner.batch_size, n_actions, learner.pattern_size), float(cap))
    start = np.full((learner.batch_size, n_actions), float(cap))
    for b in range(learner.batch_size):
        felt = goal_steps[b][goal_steps[b] >= 0]
        learner.refit(b, marked=felt)
        if learner.models[b] is None:
            continue  # nothing felt: every action looks alike
        model, states = learner.models[b], learner.walk_states(b)
        m = len(model.prior)
        rate = np.bincount(states[felt], minlength=m) / np.maximum(1, np.bincount(states, minlength=m))
        q = values(model.T[:n_actions], rate, cap)
        tables[b][:, model.unit] = q
        v = np.where(rate >= 1.0, 0.0, q.min(axis=0))
        first = first_steps[b][first_steps[b] >= 0]
        events = np.asarray(learner.events[b])[first]
        for a in range(n_actions):
            seen = first[events == a]
            if len(seen):
                start[b, a] = 1.0 + v[states[seen]].mean()
        known = start[b] < cap
        if known.any():  # an action never seen to move from the start: as if refused there
            start[b, ~known] = min(float(cap), 1.0 + start[b, known].min())
    return tables, start
