"""The layout a recording opens on in the rerun viewer."""

from __future__ import annotations

import rerun.blueprint as rrb


def blueprint(command: str) -> rrb.Blueprint:
    """The layout a recording opens on: the 3D view, the MSOM panel, the curves."""
    curves = (
        [
            rrb.TimeSeriesView(origin="/reach/attempts", name="attempts per epoch"),
            rrb.TimeSeriesView(origin="/reach/reward", name="reward per epoch"),
        ]
        if command == "reach"
        else [
            rrb.TimeSeriesView(origin="/identify/belief", name="belief over objects"),
            rrb.TextLogView(origin="/identify/tries", name="tries"),
        ]
        if command == "identify"
        else [
            rrb.TimeSeriesView(origin="/metrics/p_max", name="P_max"),
            rrb.TimeSeriesView(origin="/metrics/d_geodesic", name="D_geodesic"),
        ]
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="hand and object"),
                rrb.Horizontal(
                    rrb.TimeSeriesView(origin="/slip", name="slip channels"),
                    rrb.TextLogView(origin="/slip/events", name="slip events"),
                ),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="/msom/activity", name="MSOM activity"),
                    rrb.Spatial2DView(origin="/msom/unit_location", name="unit -> location"),
                ),
                rrb.TensorView(origin="/msom/hit_map", name="hit map"),
                *curves,
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
