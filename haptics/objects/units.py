"""The units of a mesh file: the one that gives the object a plausible size, or the one a user gives.

A file says nothing of its units. Objects keep their real sizes: metres where the object's
largest extent is plausible in metres (MuJoCo's unit and the robotics packages'), else the unit
of the file's kind (``UNIT_ORDER``) that makes it a thing a hand explores, else it is fitted to
the hand, saying so; an object model (MJCF, URDF) is metres whatever its size.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from haptics.objects.formats import BadMesh

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
"""File units a user can name (``--units``), in metres."""
CELL_METRES = 0.05
"""One cell in metres (``haptics.physics.scene.SceneConfig.cell``): the hand's pads are 4.5 cm."""
METRES_RANGE = (0.02, 2.5)
"""Largest extent, in metres, of an object read in metres when its file does not say (2 cm to
2.5 m: pybullet_data ships a 1 m football, a 1.5 m torus and a 2 m open box at their files'
sizes). Metres come first: they are MuJoCo's unit and the robotics packages'."""
OTHER_RANGE = (0.03, 1.0)
"""Largest extent, in metres, that makes a reading in another unit plausible (3 cm to 1 m: things
a hand explores). Narrower than metres': 117 units of a robot link in mm would be 1.17 m in cm."""
UNIT_ORDER = {".stl": ("mm", "cm")}
"""The units tried after metres, by file suffix: STL files come mostly from CAD and 3D printing,
in millimetres; other files (scans, game assets) in centimetres first. Inches are not guessed:
any size they would make plausible, centimetres or millimetres make plausible first."""
OTHER_UNITS = ("cm", "mm")
FITTED_CELLS = 4.0
"""Largest extent, in cells (20 cm), of a curved mesh that no unit makes a plausible size."""


@dataclasses.dataclass(frozen=True)
class Scale:
    """How the file's numbers become cells."""

    cells_per_unit: float
    how: str
    """What was chosen and why, for ``mesh-info`` (``metres``, ``cm: in metres it would be 10.3 m``...)."""
    unit: str | None = None
    """The unit chosen (``m``, ``cm``, ``mm``, ``in``), or None (fitted, own grid, ``--scale``)."""


def _shown_metres(metres: float) -> str:
    if metres >= 1000:
        return f"{metres / 1000:.3g} km"
    if metres >= 1:
        return f"{metres:.3g} m"
    if metres >= 0.01:
        return f"{100 * metres:.3g} cm"
    return f"{1000 * metres:.3g} mm"


def choose_units(path: Path, largest: float, model: bool = False) -> Scale:
    """The unit that gives the file's largest extent (``largest``, in file units) a plausible
    size: metres where that lies in ``METRES_RANGE`` (always for an object model: MJCF and URDF
    are metres), else the first of the suffix's ``UNIT_ORDER`` in ``OTHER_RANGE``; else fitted to
    ``FITTED_CELLS``. ``how`` says which, and what the others would have given."""
    if not largest > 0:
        raise BadMesh(f"{path}: the mesh is flat (no extent)")
    metres = 1.0 / CELL_METRES
    if model:
        return Scale(metres, "metres: an object model's unit", "m")
    lo, hi = METRES_RANGE
    if lo <= largest <= hi:
        return Scale(metres, "metres", "m")
    tried = [f"in metres it would be {_shown_metres(largest)}"]
    lo, hi = OTHER_RANGE
    for unit in UNIT_ORDER.get(path.suffix.lower(), OTHER_UNITS):
        size = largest * UNITS[unit]
        if lo <= size <= hi:
            return Scale(UNITS[unit] * metres, f"{unit}: {tried[0]}, in {unit} {_shown_metres(size)}", unit)
        tried.append(f"in {unit} {_shown_metres(size)}")
    why = "; ".join(tried)
    return Scale(
        FITTED_CELLS / largest,
        f"fitted to {FITTED_CELLS * CELL_METRES * 100:g} cm: no unit gives a "
        f"size between {_shown_metres(lo)} and {_shown_metres(hi)} ({why})",
    )


def given_scale(scale: float | None, units: str | None) -> Scale:
    """The scale a user gave: ``--scale`` (cells per file unit) or ``--units`` (one of ``UNITS``)."""
    if scale is not None and units is not None:
        raise BadMesh("give --scale or --units, not both")
    if units is not None:
        if units not in UNITS:
            raise BadMesh(f"unknown units {units!r}; use one of {', '.join(UNITS)}")
        return Scale(UNITS[units] / CELL_METRES, f"--units {units}", units)
    if not (scale is not None and np.isfinite(scale) and scale > 0):
        raise BadMesh(f"--scale must be a positive number, got {scale}")
    return Scale(float(scale), "--scale")
