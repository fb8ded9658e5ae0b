"""A modern Hopfield sequence learner, batched over hands (torch).

The paper's section 6.1 proposes a higher-capacity memory than the MSOM. This learner is a
dense associative memory of the same pattern size (``units``) with two stores:

- **observation memories** ``E_j``: what unit ``j`` feels (the state part of x(t): bent bit,
  touch bits, landmark bits). A new observation (farther than ``novelty`` from every stored
  one) is stored in a free unit at once, one-shot, as a Hopfield network stores a pattern;
  stored ones drift towards what their unit retrieves (rate ``eta``).
- **temporal associations** ``N_a``: for each felt event ``a`` (the slip event, or none), a
  Hebbian outer product of consecutive activities, ``N_a += p(t-1) p(t)^T``: the asymmetric
  sequence rule of Sompolinsky & Kanter (1986), gated by the event.

Retrieval is one softmax update (Ramsauer et al. 2020), the query being the observation
and the bias the sequence memory's prediction:

    p(t) = softmax( log(p(t-1) T_a) - beta |o(t) - E_j|^2 ),   T_a = rows of N_a + pseudo, normalised.

With a large ``beta`` only units that store the observation can win, and among them the
temporal association decides: the same feeling at two places is told apart by the way there.
When the memory's prediction puts less than ``surprise`` of its mass on units that store the
observation (this way to this feeling is new), the observation is stored again in a free
unit, a clone for the new context. Free units run out after ``units`` memories; after that,
only the associations keep learning. Frozen (``learning = False``), nothing is stored.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import torch

from learning.learners.base import check_ranges


@dataclasses.dataclass(frozen=True)
class HopfieldConfig:
    """Size and constants of the Hopfield sequence learner (defaults in docs/decisions.md)."""

    name: ClassVar[str] = "hopfield"
    units: int = 100
    """Memory units: the pattern size (the MSOM's 10 x 10 by default)."""
    beta: float = 20.0
    """Inverse temperature of retrieval, per squared input difference."""
    novelty: float = 0.5
    """Squared distance to every stored observation above which an observation is new."""
    surprise: float = 0.05
    """Predicted mass on the observation's units below which a context clone is stored."""
    pseudo: float = 0.01
    """Pseudo-count added to every temporal association."""
    eta: float = 0.05
    """Rate at which stored observations drift towards what they retrieve."""
    init: float = 0.1
    """Scale of the random initial associations (they break the clones' symmetry)."""

    def __post_init__(self) -> None:
        checks = {
            "units": self.units >= 2,
            "beta": self.beta > 0,
            "novelty": self.novelty > 0,
            "surprise": 0 <= self.surprise <= 1,
            "pseudo": self.pseudo > 0,
            "eta": 0 <= self.eta <= 1,
            "init": self.init >= 0,
        }
        check_ranges(self, checks)

    def build(self, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]) -> HopfieldSequence:
        return HopfieldSequence(self, input_size, n_events, rngs)


class HopfieldSequence:
    """A batch of Hopfield sequence learners, one per hand (``learning.learners.base.SequenceLearner``)."""

    def __init__(self, config: HopfieldConfig, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]):
        if not 0 < n_events < input_size:
            raise ValueError(f"x(t) of {input_size} entries cannot start with {n_events} event entries")
        self.config = config
        n, batch = config.units, len(rngs)
        self.n_events = n_events
        self.E = torch.full((batch, n, input_size - n_events), 0.5, dtype=torch.float64)
        """Stored observations; free units hold 0.5 everywhere (they match nothing)."""
        init = [rng.uniform(0.0, config.init, size=(n_events + 1, n, n)) for rng in rngs]
        self.N = torch.from_numpy(np.stack(init)).to(torch.float32)
        """Temporal associations per event (the last: no event), ``[B, A + 1, n, n]``."""
        self.assigned = torch.zeros((batch, n), dtype=torch.bool)
        self.p = torch.full((batch, n), 1.0 / n, dtype=torch.float64)
        """Each hand's current activity."""
        self.stored = np.zeros(batch, dtype=np.int64)
        """Observations stored so far per hand (first ones and context clones)."""
        self.learning = True

    @property
    def batch_size(self) -> int:
        return self.E.shape[0]

    @property
    def pattern_size(self) -> int:
        return self.config.units

    def initial_pattern(self) -> np.ndarray:
        return np.full((self.batch_size, self.pattern_size), 1.0 / self.pattern_size)

    def refused(self, action: np.ndarray, rows: np.ndarray) -> None:
        """Refused tries change nothing here (x(t) follows allowed actions only)."""

    def reset_context(self, rows: np.ndarray | None = None) -> None:
        """Forget the sequence so far: the activity becomes uniform (nothing predicted)."""
        if rows is None:
            self.p[:] = 1.0 / self.pattern_size
        else:
            self.p[torch.from_numpy(np.asarray(rows))] = 1.0 / self.pattern_size

    def _prior(self, event: torch.Tensor) -> torch.Tensor:
        t = self.N[torch.arange(self.batch_size), event].to(torch.float64) + self.config.pseudo
        t = t / t.sum(dim=2, keepdim=True)
        return torch.bmm(self.p[:, None, :], t)[:, 0]

    def step(self, x: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Present x(t); returns (pattern ``[B, n]``, winner ``[B]``). Inactive rows keep their state."""
        cfg = self.config
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        act = torch.from_numpy(active)
        xt = torch.from_numpy(np.asarray(x, dtype=np.float64))
        e, o = xt[:, : self.n_events], xt[:, self.n_events :]
        event = torch.where(e.sum(dim=1) > 0.5, e.argmax(dim=1), torch.full_like(e[:, 0], self.n_events).long())
        d = ((o[:, None, :] - self.E) ** 2).sum(dim=2)
        prior = self._prior(event)
        if self.learning and active.any():
            known = torch.where(self.assigned, d, torch.full_like(d, np.inf))
            new = known.min(dim=1).values > cfg.novelty
            mass = (prior * torch.exp(-cfg.beta * d) * self.assigned).sum(dim=1)
            take = act & (new | (mass < cfg.surprise)) & (~self.assigned).any(dim=1)
            for b in torch.nonzero(take).flatten().tolist():
                j = int(torch.nonzero(~self.assigned[b])[0, 0])
                self.E[b, j] = o[b]
                self.assigned[b, j] = True
                self.N[b, :, j, :] = 0.0
                self.N[b, :, :, j] = 0.0
                self.N[b, event[b], :, j] = self.p[b].to(torch.float32)  # reached this way
                self.stored[b] += 1
            if take.any():
                d = ((o[:, None, :] - self.E) ** 2).sum(dim=2)
                prior = self._prior(event)
        post = torch.softmax(torch.log(prior.clamp_min(1e-300)) - cfg.beta * d, dim=1)
        if self.learning and active.any():
            rows = torch.nonzero(act).flatten()
            w = (post[rows] * self.assigned[rows])[:, :, None]
            self.E[rows] += cfg.eta * w * (o[rows, None, :] - self.E[rows])
            hebb = (self.p[rows, :, None] * post[rows, None, :]).to(torch.float32)
            self.N[rows, event[rows]] += hebb
        self.p[act] = post[act]
        pattern = post.numpy()
        return pattern, pattern.argmax(axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything that changes while it learns (for checkpoints)."""
        return {
            "E": self.E.numpy(),
            "N": self.N.numpy(),
            "assigned": self.assigned.numpy(),
            "p": self.p.numpy(),
            "stored": self.stored,
        }

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        for name, value in arrays.items():
            current = getattr(self, name)
            target = current.numpy() if isinstance(current, torch.Tensor) else current
            if value.shape != target.shape:
                raise ValueError(f"hopfield '{name}' has shape {value.shape}, expected {target.shape}")
            target[...] = value
