"""A learner that recovers the object's automaton by folding its walk (issue 19).

The world is a deterministic automaton with observations: an action from a hand state is
refused or leads to one next state, and what the hand feels there is a function of that state.
This learner looks for the smallest such automaton that explains the walk it felt, by **state
merging** (the family of k-tails and EDSM, Lang et al. 1998), not by expectation-maximisation:

1. Every step of the walk is a node; step t+1 hangs off step t by the event felt. The node
   carries its feeling (the state part of x(t)), the actions refused there (the hand knows
   what it tried and that nothing moved) and the action allowed.
2. **Inverse events** are learnt from the walk: event ``f`` undoes event ``e`` if merging the
   steps before and after every ``e`` then ``f`` never contradicts (below). Each edge is then
   also an edge back by its inverse, and every ``e`` then ``f`` is folded at once.
3. **Folding** (Stallings' folding of a labelled graph): two nodes taken to be one state are
   identified, and so, recursively, are their successors by one event (the automaton is
   deterministic) and, by the inverses, their predecessors. A **contradiction** is two nodes
   identified that feel differently, or one that allowed an action the other refused.
4. **Greedy merging by evidence**: in rounds, every pair of classes that feel alike is folded
   on trial; a trial without contradiction scores the information of the feelings it
   identified, ``sum log(T / count(feeling))`` nats over the pairs of classes made one (a
   common feeling matching tells little, a rare one much). Pairs are merged best first when
   they score at least ``evidence`` nats and no other partner of either, scoring within
   ``margin`` of them, contradicts the other (an ambiguous pair waits). A feeling with too
   many classes to compare all pairs (``max_pairs``) waits too, and when nothing else merges
   its largest classes are compared. The rounds end when none merges.

The classes are the learned states; the model is their transitions counted on the walk (a
clone per class, ``learning.learners.clone.CloneModel``), and from there this learner is the
clone HMM: the same filter, the same naming of states after the units that won, the same
refits at ``first_fit``, ``2 first_fit``, ... steps. Where the folding leaves more classes than
units, the largest keep a unit each and the rest are pooled, one unit per feeling.

It needs no number of states: the evidence threshold decides when two steps are one state.
What it cannot tell apart it keeps apart, never the reverse by intent; a wrong merge (two
states that agree everywhere the walk compared them) is not undone, and it blocks later
merges (their folds contradict), which leaves more classes than the world has states.
``docs/learners.md`` has what it finds on each object.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from learning.learners.base import check_ranges
from learning.learners.clone import CloneHMM, CloneModel, name_clones


@dataclasses.dataclass(frozen=True)
class FoldConfig:
    """Size and constants of the folding learner (defaults in docs/decisions.md)."""

    name: ClassVar[str] = "fold"
    units: int = 400
    """Learned states that keep a unit of their own: the pattern size (a 20 x 20 map's)."""
    first_fit: int = 1250
    """Steps felt before the first fit; later fits come each time the sequence has doubled."""
    evidence: float = 10.0
    """Nats of matched feelings a merge needs (about log of the pairs compared in a round)."""
    margin: float = 15.0
    """A pair waits while another partner of one, scoring within this many nats, contradicts the other."""
    max_pairs: int = 200_000
    """Pairs of one feeling compared in one round; a feeling with more classes waits until
    merges elsewhere have shrunk it, and when none is left to merge its largest classes are
    compared (as many as make this many pairs)."""
    last_fit: int = 0
    """No fit after this many steps (0: no limit)."""
    one_start: bool = False
    """Every sequence begins at one place (the RL start of goal-oriented learning): the first
    steps of sequences that began with the same event are taken to be one state."""

    def __post_init__(self) -> None:
        checks = {
            "units": self.units >= 2,
            "first_fit": self.first_fit >= 2,
            "evidence": self.evidence > 0,
            "margin": self.margin >= 0,
            "max_pairs": self.max_pairs >= 1,
            "last_fit": self.last_fit >= 0,
        }
        check_ranges(self, checks)

    def build(self, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]) -> FoldLearner:
        return FoldLearner(self, input_size, n_events, rngs)


class Walk:
    """The walk as a labelled graph under folding: union-find over its steps, each class with
    its feeling, the actions refused and allowed there, and one neighbour per event."""

    def __init__(self, events, symbols, refused, starts, inverse: dict[int, int]):
        steps = len(symbols)
        self.parent = list(range(steps))
        self.size = [1] * steps
        self.symbol = [int(s) for s in symbols]
        self.refused = [int(r) for r in refused]
        self.allowed = [0] * steps
        self.next: list[dict[int, int]] = [{} for _ in range(steps)]
        counts = np.bincount(symbols)
        self.info = [float(np.log(steps / max(1, c))) for c in counts]
        self._journal: list | None = None
        for t in range(steps - 1):
            e = int(events[t + 1])
            if starts[t + 1] or e < 0:
                continue
            self.next[t].setdefault(e, t + 1)  # a second edge of one event: ``fold`` folds it first
            self.allowed[t] |= 1 << e
            back = inverse.get(e)
            if back is not None:
                self.next[t + 1].setdefault(back, t)
                self.allowed[t + 1] |= 1 << back

    def find(self, x: int) -> int:
        while self.parent[x] != x:
            x = self.parent[x]
        return x

    def classes(self) -> list[int]:
        return [i for i, p in enumerate(self.parent) if p == i]

    def labels(self) -> np.ndarray:
        return np.array([self.find(t) for t in range(len(self.parent))], dtype=np.int64)

    def _set(self, array: list, i: int, value) -> None:
        if self._journal is not None:
            self._journal.append((array, i, array[i]))
        array[i] = value

    def merge(self, x: int, y: int) -> float:
        """Identify the classes of ``x`` and ``y`` and fold; the nats of the feelings identified,
        or -1 on a contradiction (the classes are then left half-folded: use ``merge_if``)."""
        work, score = [(x, y)], 0.0
        while work:
            rx, ry = (self.find(v) for v in work.pop())
            if rx == ry:
                continue
            if self.symbol[rx] != self.symbol[ry]:
                return -1.0
            if self.refused[rx] & self.allowed[ry] or self.refused[ry] & self.allowed[rx]:
                return -1.0
            if self.size[rx] < self.size[ry]:
                rx, ry = ry, rx
            self._set(self.parent, ry, rx)
            self._set(self.size, rx, self.size[rx] + self.size[ry])
            self._set(self.refused, rx, self.refused[rx] | self.refused[ry])
            self._set(self.allowed, rx, self.allowed[rx] | self.allowed[ry])
            joined = dict(self.next[rx])
            for e, v in self.next[ry].items():
                if e in joined:
                    work.append((joined[e], v))
                else:
                    joined[e] = v
            self._set(self.next, rx, joined)
            score += self.info[self.symbol[rx]]
        return score

    def merge_if(self, x: int, y: int, at_least: float = 0.0) -> float:
        """``merge``'s answer; the merge is kept when it scores ``at_least`` nats (a contradiction
        never is), else the walk is left as it was."""
        self._journal = []
        score = self.merge(x, y)
        if score < 0 or score < at_least:
            for array, i, old in reversed(self._journal):
                array[i] = old
        self._journal = None
        return score

    def trial(self, x: int, y: int) -> float:
        """``merge``'s answer, with the walk left as it was."""
        return self.merge_if(x, y, at_least=np.inf)


def _consecutive(events, starts) -> dict[tuple[int, int], list[int]]:
    """Where the walk felt event ``e`` then event ``f``: the steps t before them, by ``(e, f)``."""
    pairs: dict[tuple[int, int], list[int]] = {}
    for t in range(len(events) - 2):
        e, f = int(events[t + 1]), int(events[t + 2])
        if not (starts[t + 1] or starts[t + 2]) and e >= 0 and f >= 0:
            pairs.setdefault((e, f), []).append(t)
    return pairs


def learn_inverses(events, symbols, refused, starts) -> dict[int, int]:
    """Event pairs that undo each other, tested on the walk: ``f`` is ``e``'s inverse (and
    ``e`` is ``f``'s) when folding the steps before ``e`` and after ``f``, at every place the
    walk felt ``e`` then ``f``, never contradicts. Pairs of two events are tried before an event
    undoing itself (a half turn feels like an undo where the feelings are sparse), and pairs seen
    more often first."""
    pairs = _consecutive(events, starts)
    inverse: dict[int, int] = {}
    for (e, f), where in sorted(pairs.items(), key=lambda kv: (kv[0][0] == kv[0][1], -len(kv[1]))):
        if e in inverse or f in inverse or (e != f and (f, e) not in pairs):
            continue
        if any(symbols[t] != symbols[t + 2] for t in where):
            continue
        walk = Walk(events, symbols, refused, starts, {})
        if all(walk.merge_if(t, t + 2) >= 0 for t in where) and all(
            walk.merge_if(t, t + 2) >= 0 for t in pairs.get((f, e), [])
        ):
            inverse[e], inverse[f] = f, e
    return inverse


def fold(events, symbols, refused, starts, config: FoldConfig) -> np.ndarray:
    """The learned state (a class label) of every step of the walk.

    ``events[t]`` led to step t (-1: none), ``symbols[t]`` is its feeling, ``refused[t]`` the
    bit mask of the actions refused at step t, ``starts[t]`` true where a new sequence began."""
    inverse = learn_inverses(events, symbols, refused, starts)
    walk = Walk(events, symbols, refused, starts, inverse)
    for t in sorted(t for (e, f), where in _consecutive(events, starts).items() if inverse.get(e) == f for t in where):
        walk.merge_if(t, t + 2)  # every e then inverse(e) returns: fold it at once
    if config.one_start:
        first: dict[int, int] = {}
        for t in np.flatnonzero(starts):
            if events[t] >= 0:
                walk.merge_if(first.setdefault(int(events[t]), int(t)), int(t), 0.0)
    while True:
        merged = 0
        for x, y in _candidates(walk, config):
            if walk.find(x) != walk.find(y) and walk.merge_if(x, y, config.evidence) >= config.evidence:
                merged += 1
        if not merged:
            return walk.labels()


def _candidates(walk: Walk, config: FoldConfig) -> list[tuple[int, int]]:
    """This round's pairs of classes to merge, best first (see the module's step 4). A feeling
    with more than ``config.max_pairs`` pairs of classes waits; when no other feeling has a merge
    left, its largest classes are compared, as many as ``max_pairs`` allows."""
    by_symbol: dict[int, list[int]] = {}
    for c in walk.classes():
        by_symbol.setdefault(walk.symbol[c], []).append(c)
    most = int((1 + (1 + 8 * config.max_pairs) ** 0.5) / 2)  # n (n - 1) / 2 <= max_pairs
    found = _scored(walk, [m for m in by_symbol.values() if len(m) <= most], config)
    if not found:
        crowded = [m for m in by_symbol.values() if len(m) > most]
        found = _scored(walk, [sorted(m, key=lambda c: -walk.size[c])[:most] for m in crowded], config)
    return found


def _scored(walk: Walk, groups: list[list[int]], config: FoldConfig) -> list[tuple[int, int]]:
    """The pairs within each group of classes that merge, best first."""
    found = []
    for members in groups:
        n = len(members)
        if n < 2:
            continue
        score = np.full((n, n), -1.0)
        for i in range(n):
            for j in range(i + 1, n):
                score[i, j] = score[j, i] = walk.trial(members[i], members[j])
        clash = score < 0
        np.fill_diagonal(clash, False)
        for i, j in zip(*np.nonzero(np.triu(score >= config.evidence, 1)), strict=True):
            near = score[i, j] - config.margin
            if ((score[i] > near) & clash[j]).any() or ((score[j] > near) & clash[i]).any():
                continue
            found.append((score[i, j], members[i], members[j]))
    found.sort(key=lambda f: -f[0])
    return [(x, y) for _, x, y in found]


class FoldLearner(CloneHMM):
    """A batch of folding learners, one per hand (``learning.learners.base.SequenceLearner``):
    the clone HMM's filter on the automaton that ``fold`` finds."""

    def __init__(self, config: FoldConfig, input_size: int, n_events: int, rngs: Sequence[np.random.Generator]):
        super().__init__(config, input_size, n_events, rngs)
        batch = self.batch_size
        self.refusals: list[list[int]] = [[] for _ in range(batch)]
        """Per hand and step: the bit mask of the actions refused there."""
        self.starts: list[list[bool]] = [[] for _ in range(batch)]
        """Per hand and step: true where a new sequence began (a reset, not an action, led there)."""
        self._fresh = np.ones(batch, bool)
        self.learned: list[np.ndarray | None] = [None] * batch
        """Per hand: the learned state (a class label) of every step at the last fit, for observers."""
        self.entry: list[np.ndarray | None] = [None] * batch
        """Per hand, with ``one_start``: ``[events + 1, clones]`` how often a sequence's first
        step, felt after each event, was each clone (the belief a sequence starts from)."""

    def refused(self, action: np.ndarray, rows: np.ndarray) -> None:
        if not self.learning:
            return
        for b in np.flatnonzero(np.asarray(rows, bool)):
            if self.refusals[b] and not self._fresh[b]:  # refused where the last step felt led
                self.refusals[b][-1] |= 1 << int(action[b])

    def reset_context(self, rows: np.ndarray | None = None) -> None:
        super().reset_context(rows)
        self._fresh[slice(None) if rows is None else np.asarray(rows, bool)] = True

    def step(self, x: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        rows = np.ones(self.batch_size, bool) if active is None else np.asarray(active, bool)
        if self.learning:
            for b in np.flatnonzero(rows):
                self.refusals[b].append(0)
                self.starts[b].append(bool(self._fresh[b]))
        out = super().step(x, active)
        self._fresh[rows] = False
        return out

    def _filter(self, b: int, event: int, symbol: int | None, pattern: np.ndarray, restart: bool = False) -> None:
        """The clone HMM's filter; with ``one_start``, a sequence's first step starts from where
        first steps after this event were (``entry``), not from every clone of its feeling."""
        model, entry = self.models[b], self.entry[b]
        known = entry is not None and symbol is not None and symbol < len(model.start) - 1
        if self._fresh[b] and not restart and known:
            q = model.clones(symbol)
            f = entry[event, q]
            if f.sum() > 0:
                f = f / f.sum()
                self.belief[b] = (symbol, f)
                pattern[b] = 0.0
                pattern[b, model.unit[q]] = f
                return
        super()._filter(b, event, symbol, pattern, restart)

    def refit(self, b: int, marked: np.ndarray | None = None) -> None:
        """The clone HMM's, except that ``marked`` steps (the goal's reward felt there) are never
        one state with unmarked ones: an automaton that also explains where the goal was felt."""
        if self.felt[b]:
            self._refit(b, marked)
        self.belief[b] = None

    def _refit(self, b: int, marked: np.ndarray | None = None) -> None:
        a = np.array(self.events[b], dtype=np.int64)
        s = np.array(self.felt[b], dtype=np.int64)
        events = np.where(a >= self.n_events, -1, a)  # no event felt: no edge
        starts = np.array(self.starts[b])
        felt = s.copy()
        if marked is not None and len(marked):
            felt[np.asarray(marked, dtype=np.int64)] += len(self.symbols[b])  # a feeling of its own
        labels = fold(events, felt, np.array(self.refusals[b]), starts, self.config)
        model, z = model_of(labels, a, s, starts, len(self.symbols[b]), self.n_events, self.config.units)
        if self.config.one_start:
            entry = np.zeros((self.n_events + 1, len(model.prior)))
            np.add.at(entry, (a[starts], z[starts]), 1.0)
            self.entry[b] = entry
        model.unit = name_clones(z, np.array(self.winners[b]), len(model.prior), self.config.units)
        self.models[b] = model
        self.learned[b] = labels
        self.fits[b] += 1

    def walk_states(self, b: int) -> np.ndarray:
        """The clone of every step under the model of the last fit (``model_of``'s, exactly)."""
        if self.learned[b] is None:
            raise ValueError(f"hand {b} has no fit in this process (a loaded learner keeps no labels)")
        a, s = np.array(self.events[b], dtype=np.int64), np.array(self.felt[b], dtype=np.int64)
        k = len(self.learned[b])
        starts = np.array(self.starts[b][:k])
        n_symbols = len(self.models[b].start) - 1
        return model_of(self.learned[b], a[:k], s[:k], starts, n_symbols, self.n_events, self.config.units)[1]

    def arrays(self) -> dict[str, np.ndarray]:
        out = super().arrays()
        steps = out["seq"].shape[2]
        extra = np.full((self.batch_size, 2, steps), -1, dtype=np.int64)
        for b in range(self.batch_size):
            k = len(self.refusals[b])
            extra[b, :, :k] = [self.refusals[b], self.starts[b]]
        entry = np.zeros((self.batch_size, self.n_events + 1, self.config.units))
        for b in range(self.batch_size):
            if self.entry[b] is not None:
                entry[b, :, : self.entry[b].shape[1]] = self.entry[b]
        return {**out, "walk": extra, "fresh": self._fresh.copy(), "entry": entry}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        super().load(arrays)
        for b in range(self.batch_size):
            k = len(self.felt[b])
            self.refusals[b] = [int(v) for v in arrays["walk"][b, 0, :k]]
            self.starts[b] = [bool(v) for v in arrays["walk"][b, 1, :k]]
        self._fresh = arrays["fresh"].copy()
        for b in range(self.batch_size):
            model = self.models[b]
            has = "entry" in arrays and model is not None and self.config.one_start
            self.entry[b] = arrays["entry"][b, :, : len(model.prior)].copy() if has else None


def model_of(labels, a, s, starts, n_symbols: int, n_events: int, units: int) -> tuple[CloneModel, np.ndarray]:
    """The automaton of the classes ``labels`` as a clone model, and the clone of every step:
    one clone per class (the largest ``units - n_symbols`` of them when there are more than
    ``units``; the rest pooled, one clone per feeling), clones grouped by feeling, transitions
    counted along the walk."""
    classes, z, size = np.unique(labels, return_inverse=True, return_counts=True)
    room = units - n_symbols if len(classes) > units else len(classes)
    own = np.zeros(len(classes), bool)
    own[np.argsort(-size, kind="stable")[:room]] = True
    feeling = np.zeros(len(classes), dtype=np.int64)
    feeling[z] = s
    keys = sorted({(int(feeling[c]), c if own[c] else -1) for c in range(len(classes))})
    per_feeling = np.maximum(1, np.bincount([k[0] for k in keys], minlength=n_symbols))
    start = np.concatenate(([0], np.cumsum(per_feeling)))
    clone_of, placed = {}, np.zeros(n_symbols, dtype=np.int64)
    for sym, c in keys:
        clone_of[(sym, c)] = int(start[sym] + placed[sym])
        placed[sym] += 1
    step_clone = np.array([clone_of[(int(feeling[c]), c if own[c] else -1)] for c in z], dtype=np.int64)
    m = int(start[-1])
    T = np.zeros((n_events + 1, m, m))
    link = ~np.asarray(starts, bool)[1:]
    np.add.at(T, (a[1:][link], step_clone[:-1][link], step_clone[1:][link]), 1.0)
    rows = T.sum(axis=2, keepdims=True)
    np.divide(T, rows, out=T, where=rows > 0)
    prior = np.bincount(step_clone, minlength=m).astype(np.float64)
    return CloneModel(start=start, T=T, prior=prior, unit=np.arange(m)), step_clone
