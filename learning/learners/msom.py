"""The Merge SOM of Strickert & Hammer (2003), equations (1) to (7) of the paper, batched
(docs/model.md section 5); and the frozen map as a cache (Algorithm 1, stage 2)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from learning.learners.base import check_ranges


@dataclasses.dataclass(frozen=True)
class MSOMConfig:
    """Map size, merge parameters and training schedules."""

    name: ClassVar[str] = "msom"
    side: int = 10
    """The map is ``side x side`` units (the paper: 10 x 10)."""
    zeta: float = 0.4
    """Weight of the context distance in eq. (2), in [0, 1]; 0 gives an ordinary SOM."""
    iota: float = 0.5
    """Share of the previous winner's context in the merged context, eq. (3), in [0, 1]."""
    nu: float = 10.0
    """Sharpness of the activity a_i = exp(-nu d_i), eq. (1); > 0."""
    lr_start: float = 0.1
    """Learning rate l(t) at the first step."""
    lr_end: float = 0.01
    """Learning rate from ``decay_steps`` on (exponential decay in between)."""
    sigma_start: float | None = None
    """Neighbourhood width at the first step, in grid units; None means ``side / 2``."""
    sigma_end: float = 0.5
    """Neighbourhood width from ``decay_steps`` on."""
    decay_steps: int = 10_000
    """Training steps over which l(t) and sigma(t) decay; constant afterwards."""

    def __post_init__(self) -> None:
        checks = {
            "side": self.side >= 1,
            "zeta": 0.0 <= self.zeta <= 1.0,
            "iota": 0.0 <= self.iota <= 1.0,
            "nu": self.nu > 0,
            "lr_start": self.lr_start > 0,
            "lr_end": self.lr_end > 0,
            "sigma_end": self.sigma_end > 0,
            "decay_steps": self.decay_steps >= 1,
        }
        if self.sigma_start is not None:
            checks["sigma_start"] = self.sigma_start > 0
        check_ranges(self, checks)

    @property
    def units(self) -> int:
        return self.side * self.side

    def build(self, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]) -> MergeSOM:
        return MergeSOM(self, input_size, rngs)

    def schedule(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Learning rate and neighbourhood width after ``t`` training steps."""
        frac = np.minimum(np.asarray(t, dtype=np.float64), self.decay_steps) / self.decay_steps
        sigma0 = self.side / 2 if self.sigma_start is None else self.sigma_start
        lr = self.lr_start * (self.lr_end / self.lr_start) ** frac
        sigma = sigma0 * (self.sigma_end / sigma0) ** frac
        return lr, sigma


class MergeSOM:
    """A batch of independent Merge SOMs, one per hand.

    Each step takes x(t) ``[B, m]`` and gives the activity pattern p(t) ``[B, n^2]`` (eq. 4)
    and the winner (eq. 5); while learning, the winner's neighbourhood moves towards x(t)
    and the merged context (eqs. 6, 7).
    """

    def __init__(self, config: MSOMConfig, input_size: int, rngs: Sequence[np.random.Generator]):
        self.config = config
        n, batch = config.units, len(rngs)
        self.w = np.stack([rng.uniform(0.0, 1.0, size=(n, input_size)) for rng in rngs])
        self.c = np.zeros((batch, n, input_size))
        self.context = np.zeros((batch, input_size))
        self.t = np.zeros(batch, dtype=np.int64)
        self.learning = True
        rows, cols = np.divmod(np.arange(n), config.side)
        self._grid_d2 = (rows[:, None] - rows[None, :]) ** 2 + (cols[:, None] - cols[None, :]) ** 2

    @property
    def batch_size(self) -> int:
        return self.w.shape[0]

    @property
    def pattern_size(self) -> int:
        return self.config.units

    def initial_pattern(self) -> np.ndarray:
        """The pattern before any input: uniform (nothing is known)."""
        return np.full((self.batch_size, self.config.units), 1.0 / self.config.units)

    def refused(self, action: np.ndarray, rows: np.ndarray) -> None:
        """Refused tries change nothing here (x(t) follows allowed actions only)."""

    def reset_context(self, rows: np.ndarray | None = None) -> None:
        """Forget the sequence so far (c = 0, as at the start of training)."""
        if rows is None:
            self.context[:] = 0.0
        else:
            self.context[rows] = 0.0

    def distances(self, x: np.ndarray) -> np.ndarray:
        """Eq. (2): d_i = (1 - zeta)|x - w_i|^2 + zeta |c - c_i|^2, shape ``[B, n^2]``."""
        z = self.config.zeta
        dx = ((x[:, None, :] - self.w) ** 2).sum(-1)
        dc = ((self.context[:, None, :] - self.c) ** 2).sum(-1)
        return (1.0 - z) * dx + z * dc

    def step(self, x: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Present x(t) to the active maps; returns (pattern ``[B, n^2]``, winner ``[B]``).

        Inactive rows keep their context, weights and step count; their returned pattern and
        winner are computed but mean nothing.
        """
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        d = self.distances(x)
        winner = d.argmin(axis=1)
        # Eqs. (1), (4); shifting by the minimum distance leaves p unchanged and avoids underflow.
        a = np.exp(-self.config.nu * (d - d.min(axis=1, keepdims=True)))
        pattern = a / a.sum(axis=1, keepdims=True)
        b = np.arange(self.batch_size)
        # Eq. (3): the next context merges this winner's weights as they are before learning.
        iota = self.config.iota
        merged = (1.0 - iota) * self.w[b, winner] + iota * self.c[b, winner]
        if self.learning and active.any():
            rows = b[active]
            lr, sigma = self.config.schedule(self.t[rows])
            h = np.exp(-self._grid_d2[winner[rows]] / (2.0 * sigma[:, None] ** 2))
            step = (lr[:, None] * h)[:, :, None]
            self.w[rows] += step * (x[rows, None, :] - self.w[rows])  # eq. (6)
            self.c[rows] += step * (self.context[rows, None, :] - self.c[rows])  # eq. (7)
            self.t[rows] += 1
        self.context[active] = merged[active]
        return pattern, winner

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything that changes while it learns (for checkpoints)."""
        return {"w": self.w, "c": self.c, "context": self.context, "t": self.t}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        for name, value in arrays.items():
            current = getattr(self, name)
            if value.shape != current.shape:
                raise ValueError(f"msom '{name}' has shape {value.shape}, expected {current.shape}")
            current[...] = value


class FrozenMSOM:
    """A trained MergeSOM that no longer learns, answering from a cache.

    Frozen, the map's pattern and winner depend only on the input x(t) and the previous
    winner (which fixes the merged context), so each (hand, previous winner, input) is worked
    out once, by the map's own equations, and looked up after that. ``extra(rows, patterns)``
    gives one more float vector per new entry (e.g. a frozen generator's output), kept with it.
    Entries live in growing arrays; patterns are kept in ``dtype`` (the consumers' precision).
    """

    def __init__(self, msom: MergeSOM, extra, extra_size: int, dtype=np.float32):
        self.msom = msom
        iota = msom.config.iota
        self._merged = (1.0 - iota) * msom.w + iota * msom.c  # [B, n^2, m]: context after each winner
        self._index: list[dict] = [{} for _ in range(msom.batch_size)]
        self._extra = extra
        self._dtype = dtype
        self._patterns = np.zeros((1024, msom.pattern_size), dtype=dtype)
        self._extras = np.zeros((1024, extra_size), dtype=dtype)
        self._winners = np.zeros(1024, dtype=np.int64)
        self._size = 0
        m = msom.w.shape[2]
        self._weights = (1 << np.arange(m, dtype=np.int64)) if m <= 55 else None
        self._shift = 1 << m if m <= 55 else None
        self.previous = np.full(msom.batch_size, -1, dtype=np.int64)
        """Each hand's previous winner; -1 at the start of a sequence (context 0)."""

    @property
    def merged(self) -> np.ndarray:
        """``[B, n^2, m]`` the merged context after each winner (eq. 3)."""
        return self._merged

    def reset(self, rows: np.ndarray) -> None:
        self.previous[rows] = -1

    def _keys(self, x: np.ndarray, previous: np.ndarray) -> list:
        if self._weights is not None:  # an exact integer: previous winner and the input's bits
            return ((previous + 1) * self._shift + (x > 0.5).astype(np.int64) @ self._weights).tolist()
        bits = np.packbits(x > 0.5, axis=1)
        return [(int(p), row.tobytes()) for p, row in zip(previous, bits, strict=True)]

    def _grow(self, n: int) -> None:
        while self._size + n > len(self._winners):
            size = 2 * len(self._winners)
            self._patterns = np.resize(self._patterns, (size, self._patterns.shape[1]))
            self._extras = np.resize(self._extras, (size, self._extras.shape[1]))
            self._winners = np.resize(self._winners, size)

    def step(self, x: np.ndarray, rows: np.ndarray):
        """Patterns, winners and extras of the hands in ``rows`` (bool ``[B]``) for inputs ``x``.

        Returns ``(idx, patterns [R, n^2], winners [R], extras [R, e])``, ``idx = flatnonzero(rows)``.
        """
        idx = np.flatnonzero(rows)
        keys = self._keys(x[idx], self.previous[idx])
        slots = np.array([self._index[b].get(k, -1) for b, k in zip(idx.tolist(), keys, strict=True)], dtype=np.int64)
        missing = np.flatnonzero(slots < 0)
        if missing.size:
            b = idx[missing]
            som = self.msom
            prev = self.previous[b]
            ctx = np.where((prev >= 0)[:, None], self._merged[b, np.maximum(prev, 0)], 0.0)
            z = som.config.zeta
            d = (1.0 - z) * ((x[b][:, None, :] - som.w[b]) ** 2).sum(-1) + z * ((ctx[:, None, :] - som.c[b]) ** 2).sum(
                -1
            )
            winner = d.argmin(axis=1)
            a = np.exp(-som.config.nu * (d - d.min(axis=1, keepdims=True)))
            pattern = a / a.sum(axis=1, keepdims=True)
            self._grow(len(b))
            new = np.arange(self._size, self._size + len(b))
            self._patterns[new] = pattern
            self._winners[new] = winner
            self._extras[new] = self._extra(b, pattern)
            self._size += len(b)
            for j, i in enumerate(missing.tolist()):
                # The same key twice in one call (two hands? no: keys are per hand) cannot clash.
                self._index[int(idx[i])][keys[i]] = int(new[j])
            slots[missing] = new
        winners = self._winners[slots]
        self.previous[idx] = winners
        return idx, self._patterns[slots], winners, self._extras[slots]
