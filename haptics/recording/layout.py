"""The layout a recording opens on in the rerun viewer: one per command, each its own
application id (the viewer keeps one layout per application), every view showing something of
its own recording.

Every layout that has a hand shows it twice: the whole object from a set distance (from the
object's size), and a close view from the recorded camera ``world/eye``, which the recorder
places outside the surface over the palm at every pose, so that the pads, the contacts and the
true location are in front of it wherever the hand goes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

APP = "haptic-exploration"
LAYOUTS = ("explore", "explore-curved", "reach", "check-physics", "identify")
"""The layouts, one per command (an exploration of a curved mesh has its own)."""
VIEW_FROM = np.array([1.0, -1.4, 0.9]) / np.linalg.norm([1.0, -1.4, 0.9])
"""The direction the object is seen from (front right, above), towards the object's centre."""
DISTANCE = 2.4
"""The camera's distance from the object's centre, in the object's largest extents."""


WHOLE_RUN = rrb.TimeAxis(
    view_range=rr.encodings.TimeRange(
        start=rr.encodings.TimeRangeBoundary.infinite(), end=rr.encodings.TimeRangeBoundary.infinite()
    )
)
"""A curve's time axis over the whole run, wherever the time cursor is."""


def hit_map_stretch(locations: int, units: int) -> float:
    """How much taller than a pixel each location's row of the hit map is drawn, so that the map
    is about three times as wide as high whatever the learner's units (it stays readable)."""
    return max(1.0, units / (3.0 * max(locations, 1)))


@dataclass(frozen=True)
class Scene:
    """What the layout needs of the object: its centre and largest extent (metres)."""

    centre: tuple[float, float, float]
    size: float
    locations: int = 0
    """The object's locations (the hit map's rows)."""
    motions: bool = True
    """Whether the hand's motions (slip channels and events) are recorded: physics worlds only."""


def application_id(layout: str) -> str:
    if layout not in LAYOUTS:
        raise ValueError(f"no layout {layout!r}: one of {', '.join(LAYOUTS)}")
    return f"{APP}-{layout}"


def layout_for(command: str, curved: bool) -> str:
    """The layout of ``command``'s recording (an exploration of a curved mesh has its own)."""
    if command == "explore" and curved:
        return "explore-curved"
    return command if command in LAYOUTS else "explore"


def overview_eye(scene: Scene) -> rrb.EyeControls3D:
    """The whole object, from ``DISTANCE`` of its size along ``VIEW_FROM``."""
    centre = np.asarray(scene.centre, dtype=np.float64)
    position = centre + VIEW_FROM * DISTANCE * max(scene.size, 0.05)
    return rrb.EyeControls3D(kind="Orbital", position=position, look_target=centre, eye_up=(0.0, 0.0, 1.0))


def _hand_views(scene: Scene) -> list:
    return [
        rrb.Spatial3DView(
            origin="/world",
            contents=["+ /world/**", "- /world/eye/**"],
            name="object",
            eye_controls=overview_eye(scene),
            line_grid=rrb.LineGrid3D(visible=False),
        ),
        rrb.Spatial3DView(
            origin="/world",
            name="hand, close",
            eye_controls=rrb.EyeControls3D(tracking_entity="/world/eye"),
            line_grid=rrb.LineGrid3D(visible=False),
        ),
    ]


def _slip() -> rrb.Container:
    return rrb.Horizontal(
        rrb.TimeSeriesView(
            origin="/slip", contents=["+ /slip/**", "- /slip/events"], name="slip channels", axis_x=WHOLE_RUN
        ),
        rrb.TextLogView(origin="/slip/events", name="slip events"),
    )


def _learner(scene: Scene, side: int | None) -> list:
    """The learner's panels; with the learner's ``side`` (units: side x side) the 2D views are
    framed to hold their legends and names."""
    unit_bounds = hit_bounds = None
    if side:
        unit_bounds = rrb.VisualBounds2D(x_range=[-0.3, side * 1.6], y_range=[-0.3, side + 0.3])
        units = side * side
        high = max(scene.locations, 1) * hit_map_stretch(scene.locations, units)
        hit_bounds = rrb.VisualBounds2D(x_range=[-0.08 * units, units], y_range=[0, high])
    return [
        rrb.Horizontal(
            rrb.Spatial2DView(
                origin="/msom",
                contents=["+ /msom/activity/**", "+ /msom/winner"],
                name="activity: yellow high; ring: winner",
            ),
            rrb.Spatial2DView(origin="/msom/unit_location", name="unit -> location (face)", visual_bounds=unit_bounds),
        ),
        rrb.Spatial2DView(
            origin="/msom",  # not the map itself: its rows are drawn stretched, in /msom's frame
            contents=["+ /msom/hit_map/**"],
            name="hit map (rows: locations, columns: units; dark 0, yellow most hits)",
            visual_bounds=hit_bounds,
        ),
        rrb.Spatial2DView(origin="/input", name="input x(t) (white: 1)"),
        rrb.TimeSeriesView(
            origin="/metrics/p_max", name="P_max", plot_legend=rrb.PlotLegend("RightTop"), axis_x=WHOLE_RUN
        ),
        rrb.TimeSeriesView(
            origin="/metrics/d_geodesic", name="D_geodesic", plot_legend=rrb.PlotLegend("RightBottom"), axis_x=WHOLE_RUN
        ),
    ]


def blueprint(layout: str, scene: Scene, side: int | None = None) -> rrb.Blueprint:
    """The layout ``layout`` (one of ``LAYOUTS``) for an object ``scene`` (and a learner of
    ``side`` x ``side`` units, once known)."""
    application_id(layout)  # a known layout
    if layout == "reach":  # the object and the curves per epoch (no hand: stage 2 runs compiled)
        main = rrb.Horizontal(
            _hand_views(scene)[0],
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/reach/attempts", name="attempts per epoch", axis_x=WHOLE_RUN),
                rrb.TimeSeriesView(origin="/reach/reward", name="reward per epoch", axis_x=WHOLE_RUN),
            ),
            column_shares=[3, 2],
        )
        return rrb.Blueprint(main, collapse_panels=True)
    hand = rrb.Horizontal(*_hand_views(scene))
    left = rrb.Vertical(hand, _slip(), row_shares=[3, 1]) if scene.motions else hand
    if layout == "identify":
        right = [
            rrb.TimeSeriesView(origin="/identify/belief", name="belief over objects", axis_x=WHOLE_RUN),
            rrb.TextLogView(origin="/identify/tries", name="tries"),
        ]
    elif layout == "check-physics":
        right = [
            rrb.TimeSeriesView(origin="/check/agrees", name="physics agrees with the rules (1: yes)", axis_x=WHOLE_RUN),
            rrb.TextLogView(origin="/check/log", name="walk"),
        ]
    else:
        right = _learner(scene, side)
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(*right), column_shares=[3, 2]),
        collapse_panels=True,
    )
