"""Tactile landmarks on an object, and the object as the metrics see it (``haptics.interface.Surface``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.interface import Surface
from haptics.objects.box import Box
from haptics.objects.patches import PatchedMesh


def draw_landmarks(n_locations: int, landmarks: int, rng: np.random.Generator) -> np.ndarray:
    """``landmarks`` distinct location ids drawn uniformly without replacement, sorted
    (docs/model.md section 1)."""
    if not 0 <= landmarks <= n_locations:
        raise ValueError(f"landmarks must be between 0 and {n_locations} (locations), got {landmarks}")
    return np.sort(rng.choice(n_locations, size=landmarks, replace=False)).astype(np.int64)


def check_landmarks(obj: Box | PatchedMesh, landmarks: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Validated landmark sets: one per hand, each of distinct ids, all of one size."""
    if len(landmarks) < 1:
        raise ValueError("a world needs at least one hand (one landmark set per hand)")
    out = [np.asarray(lm, dtype=np.int64) for lm in landmarks]
    sizes = {len(lm) for lm in out}
    if len(sizes) != 1:
        raise ValueError(f"every hand needs the same number of landmarks, got {sorted(sizes)}")
    p = obj.n_locations
    for lm in out:
        if lm.size and (lm.min() < 0 or lm.max() >= p or len(set(lm.tolist())) != lm.size):
            raise ValueError(f"landmarks must be distinct location ids in 0..{p - 1}, got {lm}")
    return out


def object_surface(obj: Box | PatchedMesh, landmarks: Sequence[np.ndarray]) -> Surface:
    """The metrics' view of an object (a box, a polycube, a curved mesh): location names,
    geodesic distances, and each hand's symmetry orbits given its landmarks."""
    orbits: dict[tuple[int, ...], np.ndarray] = {}
    for lm in landmarks:
        key = tuple(int(x) for x in lm)
        if key not in orbits:
            orbits[key] = obj.symmetry_orbits(key)
    return Surface(
        names=obj.names,
        geodesic=obj.geodesic(),
        orbits=[orbits[tuple(int(x) for x in lm)] for lm in landmarks],
    )
