"""The paper's place metrics (section 3): hit map, p(l), P_max and top-h, D_geodesic.

Also the two reference levels every table shows beside them: chance, and the symmetry
ceiling of docs/model.md section 6 (what no learner can beat from egocentric input alone).
"""

from __future__ import annotations

import dataclasses

import numpy as np

TIE_RTOL = 1e-12
"""Relative tolerance under which two location probabilities count as tied."""


class HitMap:
    """Counters c(i, j): winner unit i x actual location j, one map per hand (eq. 8)."""

    def __init__(self, batch: int, units: int, locations: int):
        self.counts = np.zeros((batch, units, locations), dtype=np.int64)
        self.frozen = False
        # Eq. (8) kept up to date row by row; a unit never yet a winner knows nothing: uniform.
        self._given_unit = np.full((batch, units, locations), 1.0 / locations)

    def location_given_unit(self) -> np.ndarray:
        """Eq. (8): p(l_o | u_i), ``[B, units, p]``."""
        return self._given_unit

    def posterior(self, pattern: np.ndarray) -> np.ndarray:
        """Eq. (9): p(l_o) = sum_i p(l_o | u_i) p_i, ``[B, p]``."""
        return np.einsum("bn,bnp->bp", pattern, self._given_unit)

    def load(self, counts: np.ndarray) -> None:
        """Counts from a checkpoint; eq. (8) worked out again from them, as ``add`` keeps it."""
        self.counts[...] = counts
        totals = self.counts.sum(axis=2, keepdims=True)
        self._given_unit = np.where(totals > 0, self.counts / np.maximum(totals, 1), 1.0 / self.counts.shape[2])

    def add(self, winner: np.ndarray, location: np.ndarray) -> None:
        """Count one step per hand: its winner and its actual location."""
        if self.frozen:
            return
        b = np.arange(self.counts.shape[0])
        self.counts[b, winner, location] += 1
        row = self.counts[b, winner]
        self._given_unit[b, winner] = row / row.sum(axis=1, keepdims=True)


def top_h_hit(posterior: np.ndarray, actual: np.ndarray, h: int) -> np.ndarray:
    """Whether the actual location is among the h most probable, ``[B]`` in [0, 1].

    Ties are broken uniformly at random *in expectation*: a location tied with others for the
    last places scores the chance it would have been picked, so no fixed order of location
    ids can leak into the score.
    """
    b = np.arange(posterior.shape[0])
    v = posterior[b, actual][:, None]
    tol = TIE_RTOL * np.maximum(np.abs(v), 1e-300)
    greater = (posterior > v + tol).sum(axis=1)
    equal = (np.abs(posterior - v) <= tol).sum(axis=1)
    return np.clip((h - greater) / equal, 0.0, 1.0)


def expected_geodesic(posterior: np.ndarray, actual: np.ndarray, geodesic: np.ndarray) -> np.ndarray:
    """Eq. (11): sum_o g(l_o, actual) p(l_o), ``[B]``."""
    return (posterior * geodesic[actual]).sum(axis=1)


def window_mean(series: np.ndarray, window: int) -> np.ndarray:
    """Mean over the sliding window of ``window`` steps ending at each step, ``[B, T]``.

    The first ``window - 1`` entries average over the steps so far.
    """
    csum = np.cumsum(series, axis=1, dtype=np.float64)
    out = csum.copy()
    out[:, window:] = csum[:, window:] - csum[:, :-window]
    counts = np.minimum(np.arange(1, series.shape[1] + 1), window)
    return out / counts


@dataclasses.dataclass(frozen=True)
class Levels:
    """A figure for each metric: chance, or the symmetry ceiling."""

    p_max: float
    p_max_top: float
    d_geodesic: float


def chance(geodesic: np.ndarray, h: int) -> Levels:
    """A uniformly random guess: P_max = 1/p, top-h = h/p, D = mean geodesic distance."""
    p = geodesic.shape[0]
    return Levels(p_max=1.0 / p, p_max_top=min(h, p) / p, d_geodesic=float(geodesic.mean()))


def symmetry_ceiling(orbits: np.ndarray, visits: np.ndarray, geodesic: np.ndarray, h: int) -> Levels:
    """The best any learner can do when it can tell orbits apart but not squares within one.

    ``visits`` counts how often each location was the actual one. Within an orbit the best
    guess is its most visited square (top-h: its h most visited); the best D_geodesic guess
    is the square of least visit-weighted distance to the orbit (a floor, not a ceiling).
    """
    total = visits.sum()
    if total == 0:
        raise ValueError("no visits: the ceiling is undefined")
    pi = visits / total
    p1 = ph = d = 0.0
    for label in np.unique(orbits):
        members = np.flatnonzero(orbits == label)
        w = np.sort(pi[members])[::-1]
        p1 += w[0]
        ph += w[:h].sum()
        d += (geodesic[:, members] @ pi[members]).min()
    return Levels(p_max=float(p1), p_max_top=float(ph), d_geodesic=float(d))
