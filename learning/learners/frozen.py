"""A frozen learner other than the MSOM, as stage 2 of Algorithm 1 uses it (``FrozenMSOM``'s interface)."""

from __future__ import annotations

import numpy as np

from learning.learners.base import SequenceLearner


class FrozenLearner:
    """A frozen learner other than the MSOM, with ``FrozenMSOM``'s interface and no cache: its
    next pattern depends on its whole activity, not on a previous winner, so it is computed."""

    def __init__(self, learner: SequenceLearner, extra):
        self.learner = learner
        self._extra = extra
        self.previous = np.full(learner.batch_size, -1, dtype=np.int64)
        """Each hand's previous winner (kept for checkpoints; the learner holds its own state)."""

    def reset(self, rows: np.ndarray) -> None:
        self.previous[rows] = -1
        self.learner.reset_context(rows)

    def step(self, x: np.ndarray, rows: np.ndarray):
        idx = np.flatnonzero(rows)
        patterns, winners = self.learner.step(x, active=rows)
        self.previous[idx] = winners[idx]
        return idx, patterns[idx].astype(np.float32), winners[idx], self._extra(idx, patterns[idx].astype(np.float32))
