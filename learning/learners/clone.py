"""A clone-structured hidden Markov model as a sequence learner (batched over hands, numpy).

The same feeling (the state part of x(t)) arises at many places on the object; what tells
them apart is the way there. A clone-structured HMM (Dedieu et al. 2019; George et al. 2021,
"clone-structured cognitive graphs") gives each observation symbol a fixed set of hidden
*clones* that emit it and nothing else, and learns event-conditioned transitions between
clones, ``T[a, i, j] = P(clone j next | clone i, event a)``, by expectation-maximisation
(Baum-Welch) on the sequence felt so far. The activity pattern is the filtered belief over
clones, ``p(t) ∝ (p(t-1) T_a) ⊙ [clone emits o(t)]``: the learner localises itself by
following the way it came, as the actual hand would by path integration.

Learning is in batch refits, not per step: the sequence so far is kept, and after
``first_fit`` steps, and again each time it has doubled, the model is fitted afresh
(``iterations`` EM sweeps from a random start drawn from the hand's seed and the fit's
number). Between refits the pattern is the filter under the current model. A refit makes new clones, so each refit
names them after the units that won over the sequence so far (the assignment that best
agrees with the previous winners, by the Hungarian method): the hit map that an observer
counted under the old model keeps its meaning as far as the two models agree.

Clones are shared out among the symbols seen in proportion to how often each was felt, with
``reserve`` of the units kept back for symbols first felt after the fit; a symbol without
clones (new since the last fit) gives a uniform pattern. Frozen (``learning = False``), the
model and the kept sequence stop changing; the filter still follows the input.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from scipy.optimize import linear_sum_assignment

from learning.learners.base import check_ranges


@dataclasses.dataclass(frozen=True)
class CloneConfig:
    """Size and constants of the clone-structured HMM (defaults in docs/decisions.md)."""

    name: ClassVar[str] = "clone"
    units: int = 400
    """Clones in all: the pattern size (a 20 x 20 map's)."""
    first_fit: int = 1250
    """Steps felt before the first fit; later fits come each time the sequence has doubled."""
    iterations: int = 40
    """EM sweeps per fit."""
    pseudo: float = 1e-3
    """Pseudo-count added to every observed block of transitions at each M step."""
    reserve: float = 0.1
    """Fraction of the units kept back, at a fit, for symbols not yet felt."""
    last_fit: int = 0
    """No fit after this many steps (0: no limit): the hit map then counts one model."""

    def __post_init__(self) -> None:
        checks = {
            "units": self.units >= 2,
            "first_fit": self.first_fit >= 2,
            "iterations": self.iterations >= 1,
            "pseudo": self.pseudo > 0,
            "reserve": 0 <= self.reserve < 1,
            "last_fit": self.last_fit >= 0,
        }
        check_ranges(self, checks)

    def build(self, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]) -> CloneHMM:
        return CloneHMM(self, input_size, n_events, rngs)


@dataclasses.dataclass
class CloneModel:
    """One hand's fitted model: clone ranges per symbol, transitions, clone -> unit names."""

    start: np.ndarray
    """``[S + 1]`` clones of symbol s are ``start[s]:start[s + 1]``."""
    T: np.ndarray
    """``[A + 1, M, M]`` transition probabilities (rows of unseen (clone, event) pairs are 0)."""
    prior: np.ndarray
    """``[M]`` how often each clone was occupied (the belief when the way there is unknown)."""
    unit: np.ndarray
    """``[M]`` the unit (pattern entry) that names each clone."""

    def clones(self, s: int) -> slice:
        return slice(int(self.start[s]), int(self.start[s + 1]))


def allocate(counts: np.ndarray, units: int, reserve: float) -> np.ndarray:
    """Clones per symbol: at least one each, in proportion to ``counts``, within the budget."""
    budget = max(len(counts), int(units * (1.0 - reserve)))
    if len(counts) > units:
        raise ValueError(f"{len(counts)} distinct feelings need more clones than the {units} units")
    share = counts / counts.sum() * budget
    n = np.maximum(1, np.floor(share).astype(np.int64))
    while n.sum() > budget:
        n[np.argmax(n)] -= 1
    for s in np.argsort(-(share - np.floor(share)))[: budget - n.sum()]:
        n[s] += 1
    return n


def fit(
    a: np.ndarray, s: np.ndarray, n_symbols: int, n_events: int, config: CloneConfig, rng, stepwise: bool = False
) -> CloneModel:
    """Baum-Welch on one sequence of events ``a`` (``a[t]`` led to step t) and symbols ``s``.

    ``stepwise`` sums the expected counts step by step, the textbook way: the reference that
    the tests and ``scripts/bench_clone.py`` hold the blocked sums to."""
    n = allocate(np.bincount(s, minlength=n_symbols).astype(np.float64), config.units, config.reserve)
    start = np.concatenate(([0], np.cumsum(n)))
    m = int(start[-1])
    sl = [slice(int(start[q]), int(start[q + 1])) for q in range(n_symbols)]
    # The steps of each block (event, symbol before, symbol after): its expected counts are
    # summed in one product per block, not step by step.
    keys = np.stack([a[1:], s[:-1], s[1:]], axis=1)
    blocks, which = np.unique(keys, axis=0, return_inverse=True)
    steps_of = [np.flatnonzero(which == i) + 1 for i in range(len(blocks))]
    T = np.zeros((n_events + 1, m, m))
    for e, p, q in blocks:
        T[e, sl[p], sl[q]] = rng.uniform(0.0, 1.0, (n[p], n[q]))
    _normalise(T)
    width = int(n.max())
    for _ in range(config.iterations):
        fw = _forward(T, a, s, sl, width)
        bw = np.zeros_like(fw)
        b = np.ones(n[s[-1]])
        bw[-1, : len(b)] = b
        for t in range(len(s) - 1, 0, -1):
            b = T[a[t], sl[s[t - 1]], sl[s[t]]] @ b
            b /= b.sum()
            bw[t - 1, : len(b)] = b
        counts = np.zeros_like(T)
        if stepwise:
            for t in range(1, len(s)):
                e, p, q = a[t], s[t - 1], s[t]
                xi = fw[t - 1, : n[p], None] * T[e, sl[p], sl[q]] * bw[t, None, : n[q]]
                counts[e, sl[p], sl[q]] += xi / xi.sum()
        else:
            for (e, p, q), ts in zip(blocks, steps_of, strict=True):
                block = T[e, sl[p], sl[q]]
                f, g = fw[ts - 1, : n[p]], bw[ts, : n[q]]
                z = ((f @ block) * g).sum(axis=1)
                counts[e, sl[p], sl[q]] = block * ((f / z[:, None]).T @ g)
        for e, p, q in blocks:
            counts[e, sl[p], sl[q]] += config.pseudo
        T = counts
        _normalise(T)
    fw = _forward(T, a, s, sl, width)
    prior = np.zeros(m)
    for q in range(n_symbols):
        prior[sl[q]] = fw[s == q, : n[q]].sum(axis=0)
    return CloneModel(start=start, T=T, prior=prior, unit=np.arange(m))


def _normalise(T: np.ndarray) -> None:
    rows = T.sum(axis=2, keepdims=True)
    np.divide(T, rows, out=T, where=rows > 0)


def _forward(T: np.ndarray, a: np.ndarray, s: np.ndarray, sl: list[slice], width: int) -> np.ndarray:
    """``[steps, width]`` filtered beliefs over each step's clones (zero-padded)."""
    out = np.zeros((len(s), width))
    q = sl[s[0]]
    f = np.full(q.stop - q.start, 1.0 / (q.stop - q.start))
    out[0, : len(f)] = f
    for t in range(1, len(s)):
        f = f @ T[a[t], sl[s[t - 1]], sl[s[t]]]
        f /= f.sum()
        out[t, : len(f)] = f
    return out


def viterbi(model: CloneModel, a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The most probable clone at each step of a sequence the model was fitted on."""
    steps = len(s)
    sl = [model.clones(q) for q in range(len(model.start) - 1)]
    q = sl[s[0]]
    f = np.full(q.stop - q.start, 1.0 / (q.stop - q.start))
    back = []
    for t in range(1, steps):
        scores = f[:, None] * model.T[a[t], sl[s[t - 1]], sl[s[t]]]
        back.append(scores.argmax(axis=0))
        g = scores.max(axis=0)
        f = g / g.sum()
    z = np.zeros(steps, dtype=np.int64)
    j = int(f.argmax())
    for t in range(steps - 1, 0, -1):
        z[t] = sl[s[t]].start + j
        j = int(back[t - 1][j])
    z[0] = sl[s[0]].start + j
    return z


def name_clones(clones: np.ndarray, winners: np.ndarray, m: int, units: int) -> np.ndarray:
    """Unit names for ``m`` clones: the one-to-one assignment under which the clone path
    ``clones`` agrees most often with the units that won, ``winners``."""
    agree = np.zeros((m, units))
    np.add.at(agree, (clones, winners), 1.0)
    rows, cols = linear_sum_assignment(agree, maximize=True)
    unit = np.empty(m, dtype=np.int64)
    unit[rows] = cols
    return unit


class CloneHMM:
    """A batch of clone-structured HMMs, one per hand (``learning.learners.base.SequenceLearner``)."""

    def __init__(self, config: CloneConfig, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]):
        if not 0 < n_events < input_size:
            raise ValueError(f"x(t) of {input_size} entries cannot start with {n_events} event entries")
        self.config = config
        self.n_events = n_events
        self.seeds = np.array([int(rng.integers(2**62)) for rng in rngs], dtype=np.int64)
        """Each hand's fits draw from ``default_rng([seed, fit number])``: resumable exactly."""
        batch = len(self.seeds)
        self.symbols: list[dict[tuple[int, ...], int]] = [{} for _ in range(batch)]
        self.events: list[list[int]] = [[] for _ in range(batch)]
        self.felt: list[list[int]] = [[] for _ in range(batch)]
        self.winners: list[list[int]] = [[] for _ in range(batch)]
        self.models: list[CloneModel | None] = [None] * batch
        self.belief: list[tuple[int, np.ndarray] | None] = [None] * batch
        """Per hand: (symbol, belief over its clones) at the last step, or None (way unknown)."""
        self.fits = np.zeros(batch, dtype=np.int64)
        self.pattern = self.initial_pattern()
        """Each hand's last pattern (an inactive hand's is returned unchanged)."""
        self.learning = True

    @property
    def batch_size(self) -> int:
        return len(self.seeds)

    @property
    def pattern_size(self) -> int:
        return self.config.units

    def initial_pattern(self) -> np.ndarray:
        return np.full((self.batch_size, self.pattern_size), 1.0 / self.pattern_size)

    def refused(self, action: np.ndarray, rows: np.ndarray) -> None:
        """Refused tries change nothing here (x(t) follows allowed actions only)."""

    def reset_context(self, rows: np.ndarray | None = None) -> None:
        """Forget the way so far: the next belief is the clones' occupancy."""
        for b in range(self.batch_size) if rows is None else np.flatnonzero(np.asarray(rows, bool)):
            self.belief[b] = None

    def step(self, x: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Present x(t); returns (pattern ``[B, n]``, winner ``[B]``). Inactive rows keep their state."""
        x = np.asarray(x, dtype=np.float64)
        active = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        pattern = self.pattern
        for b in np.flatnonzero(active):
            e = x[b, : self.n_events]
            event = int(e.argmax()) if e.sum() > 0.5 else self.n_events
            key = tuple(int(v) for v in x[b, self.n_events :] > 0.5)
            symbol = self.symbols[b].get(key)
            if symbol is None and self.learning:
                symbol = self.symbols[b][key] = len(self.symbols[b])
            self._filter(b, event, symbol, pattern)
            if self.learning:
                self.events[b].append(event)
                self.felt[b].append(symbol)
                self.winners[b].append(int(pattern[b].argmax()))
                steps = len(self.felt[b])
                if self._fit_due(steps):
                    self._refit(b)
                    self._filter(b, event, symbol, pattern, restart=True)
        return pattern.copy(), pattern.argmax(axis=1)

    def _fit_due(self, steps: int) -> bool:
        """Fits at first_fit, 2 first_fit, 4 first_fit, ..."""
        q, r = divmod(steps, self.config.first_fit)
        late = 0 < self.config.last_fit < steps
        return r == 0 and q & (q - 1) == 0 and not late

    def _filter(self, b: int, event: int, symbol: int | None, pattern: np.ndarray, restart: bool = False) -> None:
        model = self.models[b]
        if model is None or symbol is None or symbol >= len(model.start) - 1:
            self.belief[b] = None
            pattern[b] = 1.0 / self.pattern_size
            return
        q = model.clones(symbol)
        f = None
        last = None if restart else self.belief[b]
        if last is not None:
            p, g = last
            f = g @ model.T[event, model.clones(p), q]
            if f.sum() <= 0:
                f = None
        if f is None:
            f = model.prior[q] + 1e-12
        f = f / f.sum()
        self.belief[b] = (symbol, f)
        pattern[b] = 0.0
        pattern[b, model.unit[q]] = f

    def refit(self, b: int, marked: np.ndarray | None = None) -> None:
        """Fit hand ``b``'s model to everything it has felt (also while frozen: the planner's
        final fit at the end of stage 1); its belief starts afresh. ``marked`` steps felt
        something x(t) does not carry (the goal's reward): the clone HMM ignores them."""
        if self.felt[b]:
            self._refit(b)
        self.belief[b] = None

    def walk_states(self, b: int) -> np.ndarray:
        """The clone of every step hand ``b`` felt, under its current model (the Viterbi path)."""
        if self.models[b] is None:
            raise ValueError(f"hand {b} has no model yet (no fit)")
        return viterbi(self.models[b], np.array(self.events[b], dtype=np.int64), np.array(self.felt[b], dtype=np.int64))

    def _refit(self, b: int) -> None:
        a = np.array(self.events[b], dtype=np.int64)
        s = np.array(self.felt[b], dtype=np.int64)
        rng = np.random.default_rng([int(self.seeds[b]), int(self.fits[b])])
        model = fit(a, s, len(self.symbols[b]), self.n_events, self.config, rng)
        clones = viterbi(model, a, s)
        model.unit = name_clones(clones, np.array(self.winners[b]), len(model.prior), self.config.units)
        self.models[b] = model
        self.fits[b] += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything that changes while it learns (for checkpoints): the sequences felt, the
        symbols, and each hand's model (``T`` padded to the units)."""
        batch, n, a1 = self.batch_size, self.config.units, self.n_events + 1
        steps = max([len(f) for f in self.felt] + [0])
        seq = np.full((batch, 3, steps), -1, dtype=np.int64)
        width = max([len(next(iter(d))) for d in self.symbols if d] + [0])
        most = max([len(d) for d in self.symbols] + [0])
        table = np.full((batch, most, width), -1, dtype=np.int64)
        T = np.zeros((batch, a1, n, n))
        start = np.full((batch, n + 2), -1, dtype=np.int64)
        prior = np.zeros((batch, n))
        unit = np.full((batch, n), -1, dtype=np.int64)
        belief = np.full((batch, n + 1), -1.0)
        for b in range(batch):
            k = len(self.felt[b])
            seq[b, :, :k] = [self.events[b], self.felt[b], self.winners[b]]
            for key, i in self.symbols[b].items():
                table[b, i] = key
            model = self.models[b]
            if model is not None:
                m = len(model.prior)
                T[b, :, :m, :m] = model.T
                start[b, : len(model.start)] = model.start
                prior[b, :m] = model.prior
                unit[b, :m] = model.unit
            if self.belief[b] is not None:
                symbol, f = self.belief[b]
                belief[b, 0] = symbol
                belief[b, 1 : 1 + len(f)] = f
        return {"seq": seq, "symbols": table, "T": T, "start": start, "prior": prior, "unit": unit,
                "belief": belief, "fits": self.fits.copy(), "seeds": self.seeds.copy(),
                "pattern": self.pattern.copy()}  # fmt: skip

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        batch, n = self.batch_size, self.config.units
        expect = {"T": (batch, self.n_events + 1, n, n), "start": (batch, n + 2), "prior": (batch, n)}
        for name, shape in expect.items():
            if arrays[name].shape != shape:
                raise ValueError(f"clone '{name}' has shape {arrays[name].shape}, expected {shape}")
        for b in range(batch):
            seq = arrays["seq"][b]
            k = int((seq[1] >= 0).sum())
            self.events[b], self.felt[b], self.winners[b] = (list(map(int, row[:k])) for row in seq)
            table = arrays["symbols"][b]
            self.symbols[b] = {tuple(int(v) for v in row): i for i, row in enumerate(table) if row[0] >= 0}
            start = arrays["start"][b]
            if start[0] < 0:
                self.models[b] = None
            else:
                start = start[start >= 0]
                m = int(start[-1])
                self.models[b] = CloneModel(
                    start=start.copy(),
                    T=arrays["T"][b, :, :m, :m].copy(),
                    prior=arrays["prior"][b, :m].copy(),
                    unit=arrays["unit"][b, :m].copy(),
                )
            row = arrays["belief"][b]
            if row[0] < 0 or self.models[b] is None:
                self.belief[b] = None
            else:
                q = self.models[b].clones(int(row[0]))
                self.belief[b] = (int(row[0]), row[1 : 1 + q.stop - q.start].copy())
        self.fits = arrays["fits"].copy()
        self.seeds = arrays["seeds"].copy()
        self.pattern = arrays["pattern"].copy()
