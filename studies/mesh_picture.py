"""The picture of an object as the hand will know it (``haptics mesh-info PATH --png OUT``).

One PNG, panels side by side, each with a caption under it:

1. and 2. the surface cut into locations (a curved object's patches, a box's unit squares), seen
   from above the RL start and from below the goal, each location its own colour (neighbours
   never share one), the tactile landmarks black with their location ids, the RL start (S) and
   goal (G) marked;
3. the convex parts MuJoCo collides (each its own colour: their hulls, as MuJoCo takes them),
   titled with their count;
4. what repair changed: the surface coloured by its distance from the file's mesh (cells), with
   the file's open and non-manifold edges in red, and the list of repairs (or that nothing was
   repaired).

Everything is in cells, the frame the object lives in. Headless (matplotlib's Agg backend);
large meshes are drawn simplified (vertex clustering to at most ``MAX_FACES`` faces a panel),
so that a picture takes a second or two whatever the mesh.
"""

from __future__ import annotations

import dataclasses
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # never a window
import matplotlib.pyplot as plt
import numpy as np
import trimesh
from matplotlib import colors as mcolors
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from haptics.files import check_writable
from haptics.objects.box import Box, face_normal
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube

FIGSIZE = (20.0, 7.2)
"""Inches; at ``DPI`` the PNG is ``PIXELS`` wide and high."""
DPI = 100
PIXELS = (round(FIGSIZE[0] * DPI), round(FIGSIZE[1] * DPI))
MAX_FACES = 6000
"""Most triangles drawn in one panel (more are simplified by vertex clustering)."""
CAPTION_WIDTH = 70
"""Characters of a caption line under one panel."""
CAPTION_LINES = 11
ZOOM, TALL_ZOOM = 1.0, 0.85
"""How much of its panel a 3D view fills (matplotlib leaves wide margins at 1; a tall object
fills the height already)."""
STILL = 5e-4
"""Distances below this many cells are shown as no movement (float noise)."""
MAX_LABELS = 60
"""Most landmark labels written in one view (more: the landmarks are only painted black)."""
VIEWS = ((25.0, -125.0), (-25.0, 55.0))
"""``(elevation, azimuth)`` of the two views of the surface: from above the RL start's corner
(smallest x and y, on top), and from below the goal's (largest x and y, underneath)."""
FACING = 0.15
"""A location's label is written in each view its normal turns towards by more than this
(cosine), and at least in the view it turns towards most."""
LANDMARK = (0.08, 0.08, 0.08)
START, GOAL = "#00a651", "#d7191c"
PALETTE = [
    mcolors.to_rgb(c)
    for c in (
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22",
        "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94", "#f7b6d2",
        "#dbdb8d", "#9edae5", "#7f7f7f", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173",
    )
]  # fmt: skip
"""Qualitative colours (tab20 and tab20b's darker ones) for locations and parts."""


@dataclasses.dataclass
class _Surface:
    """Triangles to draw and the locations they belong to (cells)."""

    triangles: np.ndarray
    """``[n, 3, 3]``."""
    location: np.ndarray
    """``[n]`` location id of each triangle."""
    probes: np.ndarray
    """``[n, 3]`` a point of the object's true surface under each triangle (drawn triangles of
    a simplified mesh lie off it): where distances to the file's mesh are measured."""
    normals: np.ndarray
    """``[n, 3]`` the true surface's outward normal under each triangle (for light and culling)."""
    closed: bool
    """Watertight with outward normals: faces turned away from the camera may be left out."""


@dataclasses.dataclass
class _Locations:
    """What panel 1 needs to know of an object's locations."""

    surface: _Surface
    n: int
    centres: np.ndarray
    normals: np.ndarray
    adjacent: np.ndarray
    """``[e, 2]`` neighbouring location pairs."""
    start: int
    goal: int
    size: tuple[float, float, float]
    kind: str
    """``patches`` or ``unit squares``."""


def draw_object(
    obj: PatchedMesh | Box,
    out: Path,
    landmarks: Sequence[int] = (),
    parts=None,
    original: trimesh.Trimesh | None = None,
    repairs: Sequence[Any] = (),
) -> Path:
    """Draw ``obj`` as the hand will know it into the PNG ``out``; returns ``out``.

    ``landmarks`` are location ids; ``parts`` the collision parts (``ConvexParts``, or a list of
    ``(vertices, faces)`` in cells; default: ``obj.collision_parts()`` for a curved object, the
    cells for a polycube, the box itself for a box); ``original`` the file's mesh before repair,
    in the same cells frame as ``obj``; ``repairs`` what was done to it (objects or dicts with
    ``name``, ``detail``, ``deviation`` (cells) and ``volume_change`` (relative, or None))."""
    out = check_writable(Path(out), "picture")
    locations = _locations(obj)
    landmarks = [int(x) for x in landmarks]
    wrong = [x for x in landmarks if not 0 <= x < locations.n]
    if wrong:
        raise ValueError(f"landmarks {wrong} are not location ids of {obj!r} (0 to {locations.n - 1})")
    fig = plt.figure(figsize=FIGSIZE, dpi=DPI)
    grid = fig.add_gridspec(2, 4, height_ratios=[5.0, 1.7], left=0.01, right=0.985, top=0.91, bottom=0.0,
                            wspace=0.06, hspace=0.02)  # fmt: skip
    name = getattr(obj, "name", "object")
    size = " x ".join(f"{s:.3g}" for s in locations.size)
    fig.suptitle(f"{name}: {locations.n} {locations.kind}, {size} cells (1 cell = 5 cm, the palm)", fontsize=14)
    colours = _location_colours(locations.n, locations.adjacent)
    for column, (view, label) in enumerate(zip(VIEWS, ("from above the start", "from below the goal"), strict=True)):
        ax = fig.add_subplot(grid[0, column], projection="3d")
        _draw_locations(ax, locations, colours, landmarks, view)
        ax.set_title(f"{locations.kind.capitalize()} {label}", fontsize=12)
    _caption(fig.add_subplot(grid[1, 0:2]), _locations_caption(locations, landmarks), 2 * CAPTION_WIDTH)
    ax = fig.add_subplot(grid[0, 2], projection="3d")
    pieces, how = _parts(obj, parts)
    if parts is None and isinstance(obj, Box):
        _draw_cells(ax, obj, locations)  # their outer squares: a polycube may have thousands of cells
    else:
        _draw_parts(ax, pieces, locations.size)
    ax.set_title(f"{len(pieces)} collision part{'s' if len(pieces) != 1 else ''} (MuJoCo)", fontsize=12)
    _caption(fig.add_subplot(grid[1, 2]), how)
    ax = fig.add_subplot(grid[0, 3], projection="3d")
    text, scale = _draw_repair(ax, locations, original, repairs)
    if scale is not None:  # the colour bar of the distances, upright in the panel's top left corner
        box = grid[0, 3].get_position(fig)
        cax = fig.add_axes((box.x0 + 0.012, box.y0 + 0.5 * box.height, 0.007, 0.42 * box.height))
        bar = fig.colorbar(scale, cax=cax)
        bar.set_label("distance from the file's mesh (cells)", fontsize=8, labelpad=2)
        bar.ax.tick_params(labelsize=7, pad=1)
    _caption(fig.add_subplot(grid[1, 3]), text)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return out


# -- what is drawn ---------------------------------------------------------------------------------


def _locations(obj: PatchedMesh | Box) -> _Locations:
    if isinstance(obj, PatchedMesh):
        mesh = obj.mesh
        tris, source = _simplified(mesh.vertices, mesh.faces, np.arange(len(mesh.faces)), MAX_FACES)
        return _Locations(
            surface=_Surface(
                tris,
                obj.face_patch[source],
                mesh.triangles_center[source],
                mesh.face_normals[source],
                closed=bool(obj.raw.is_watertight),
            ),
            n=obj.n_locations,
            centres=np.asarray(obj.centres, dtype=np.float64),
            normals=np.asarray(obj.normals, dtype=np.float64),
            adjacent=np.asarray(obj.adjacent, dtype=np.int64).reshape(-1, 2),
            start=int(obj.start),
            goal=int(obj.goal),
            size=tuple(float(s) for s in obj.size),
            kind="patches",
        )
    tris, loc, normals = [], [], []
    for location in obj.locations:
        square, normal = _square(location.face, np.array(location.centre) / 2.0)
        tris += [square[[0, 1, 2]], square[[0, 2, 3]]]
        loc += [location.id, location.id]
        normals.append(normal)
    pairs = sorted({(min(i, j), max(i, j)) for i in range(obj.n_locations) for j in obj.neighbours(i)})
    return _Locations(
        surface=_Surface(
            np.array(tris), np.array(loc), np.array(tris).mean(axis=1), np.repeat(normals, 2, axis=0), closed=True
        ),
        n=obj.n_locations,
        centres=np.array([loc.centre for loc in obj.locations], dtype=np.float64) / 2.0,
        normals=np.array(normals, dtype=np.float64),
        adjacent=np.array(pairs, dtype=np.int64).reshape(-1, 2),
        start=int(obj.location_at(obj.start_centre)),
        goal=int(obj.location_at(obj.goal_centre)),
        size=tuple(float(s) for s in obj.size),
        kind="unit squares",
    )


def _square(face: str, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four corners (counter-clockwise seen from outside) of the unit square on ``face``
    centred at ``centre`` (cells), and its outward normal."""
    axis, sign = "xyz".index(face[1]), 1.0 if face[0] == "+" else -1.0
    a, b = (axis + 1) % 3, (axis + 2) % 3  # a x b = the axis: counter-clockwise from outside when sign > 0
    corners = []
    for du, dv in ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)):
        p = centre.copy()
        p[a] += du
        p[b] += dv * sign
        corners.append(p)
    normal = np.zeros(3)
    normal[axis] = sign
    return np.array(corners), normal


def _parts(obj: PatchedMesh | Box, parts) -> tuple[list[tuple[np.ndarray, np.ndarray]], str]:
    """The parts as ``(vertices, faces)`` and a line saying what they are."""
    if parts is not None:
        pieces = list(getattr(parts, "parts", parts))
        describe = getattr(parts, "describe", None)
        how = describe() if callable(describe) else f"{len(pieces)} convex parts"
        return pieces, how
    if isinstance(obj, PatchedMesh):
        found = obj.collision_parts()
        return list(found.parts), found.describe()
    if isinstance(obj, Polycube):
        cells = sorted(obj.cells)
        pieces = [_cube(np.array(c, dtype=np.float64), np.ones(3)) for c in cells]
        return pieces, f"{len(cells)} box geoms, one per cell"
    return [_cube(np.zeros(3), np.array(obj.size, dtype=np.float64))], "one box: its hull is exact"


def _hull(vertices: np.ndarray, faces: np.ndarray, budget: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """A part as MuJoCo collides it: the convex hull of its vertices (wound outwards; of fewer
    vertices, clustered on a grid, when it has more than ``budget`` faces), or the part as given
    when it has no volume; and whether it is closed."""
    points = vertices
    try:
        for _ in range(30):
            hull = trimesh.convex.convex_hull(points)
            if len(hull.faces) <= budget:
                break
            step = 0.05 * float(np.ptp(vertices, axis=0).max()) * (1.3**_)
            points = np.unique(np.round(vertices / step), axis=0) * step
    except Exception:  # flat or too few points: qhull refuses
        return vertices, faces, False
    return np.asarray(hull.vertices), np.asarray(hull.faces), bool(hull.is_watertight)


def _cube(low: np.ndarray, extent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    box = trimesh.creation.box(extents=extent)
    return np.asarray(box.vertices) + low + extent / 2.0, np.asarray(box.faces)


def _simplified(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, budget: int):
    """``(triangles [n, 3, 3], labels [n])``: the mesh as it is when it has at most ``budget``
    faces, else simplified by clustering its vertices on a grid (each kept face keeps the label
    of the first face that became it)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    labels = np.asarray(labels)
    if len(faces) <= budget:
        return vertices[faces], labels
    area = float(trimesh.triangles.area(vertices[faces]).sum())
    step = max(np.sqrt(2.0 * area / budget), 1e-9)
    low = vertices.min(axis=0)
    for _ in range(40):
        keys = np.floor((vertices - low) / step).astype(np.int64)
        _, cluster, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        cluster = cluster.ravel()
        sums = np.zeros((len(counts), 3))
        np.add.at(sums, cluster, vertices)
        merged = sums / counts[:, None]
        f = cluster[faces]
        keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        f, lab = f[keep], labels[keep]
        _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
        first = np.sort(first)
        if len(first) <= budget:
            return merged[f[first]], lab[first]
        step *= 1.25
    return merged[f[first[:budget]]], lab[first[:budget]]


# -- colours ---------------------------------------------------------------------------------------


def _location_colours(n: int, adjacent: np.ndarray) -> np.ndarray:
    """``[n, 3]`` colours from ``PALETTE`` such that neighbours never share one (and, where the
    palette allows, neither do neighbours of neighbours)."""
    near = [set() for _ in range(n)]
    for i, j in adjacent.tolist():
        near[i].add(j)
        near[j].add(i)
    choice = np.full(n, -1, dtype=np.int64)
    used = np.zeros(len(PALETTE))
    for i in range(n):
        strong = np.zeros(len(PALETTE))
        weak = np.zeros(len(PALETTE))
        for j in near[i]:
            if choice[j] >= 0:
                strong[choice[j]] += 1
            for k in near[j]:
                if k != i and choice[k] >= 0:
                    weak[choice[k]] += 1
        cost = 1000.0 * strong + 10.0 * weak + used + 0.001 * np.arange(len(PALETTE))
        choice[i] = int(np.argmin(cost))
        used[choice[i]] += 1
    return np.array([PALETTE[c] for c in choice]).reshape(n, 3)


def _shaded(base: np.ndarray, normals: np.ndarray, view: tuple[float, float]) -> np.ndarray:
    """Face colours lit from the camera and above: ``[n, 4]`` RGBA."""
    light = _camera(view) + np.array([0.0, 0.0, 0.6])
    light /= np.linalg.norm(light)
    lit = np.clip(np.abs(normals @ light), 0.0, 1.0)
    rgb = np.clip(base * (0.4 + 0.6 * lit**1.5)[:, None], 0.0, 1.0)
    return np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1)


def _camera(view: tuple[float, float]) -> np.ndarray:
    """Unit vector from the object towards matplotlib's camera at ``(elevation, azimuth)``."""
    elev, azim = np.radians(view[0]), np.radians(view[1])
    return np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])


def _normals(triangles: np.ndarray) -> np.ndarray:
    n = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


# -- panels ----------------------------------------------------------------------------------------


def _frame(ax, size: Sequence[float], view: tuple[float, float] = VIEWS[0], axes: bool = True) -> None:
    """Equal aspect over the object's bounding box, a light frame, the view."""
    size = np.maximum(np.asarray(size, dtype=np.float64), 1e-6)
    pad = 0.04 * size.max()
    for set_lim, s in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), size, strict=True):
        set_lim(-pad, s + pad)
    tall = size[2] > 1.15 * max(size[0], size[1])
    ax.set_box_aspect(size + 2 * pad, zoom=TALL_ZOOM if tall else ZOOM)
    ax.view_init(elev=view[0], azim=view[1])
    if not axes:
        ax.set_axis_off()
        return
    ax.tick_params(labelsize=7, pad=0)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 5, 10]))
        axis.pane.set_alpha(0.08)
        axis._axinfo["grid"]["linewidth"] = 0.3
    ax.set_xlabel("x", fontsize=8, labelpad=-6)
    ax.set_ylabel("y", fontsize=8, labelpad=-6)
    ax.set_zlabel("z", fontsize=8, labelpad=-6)


def _visible(normals: np.ndarray, closed: bool, view: tuple[float, float]) -> np.ndarray:
    """The faces to draw: those not turned away from the camera, on a closed surface."""
    if not closed:
        return np.ones(len(normals), bool)
    return normals @ _camera(view) > -0.05


def _draw_locations(ax, locations: _Locations, colours: np.ndarray, landmarks: list[int], view) -> None:
    surface = locations.surface
    keep = _visible(surface.normals, surface.closed, view)
    tris, loc = surface.triangles[keep], surface.location[keep]
    base = colours[loc].copy()
    marked = np.isin(loc, landmarks)
    base[marked] = LANDMARK
    face = _shaded(base, surface.normals[keep], view)
    face[marked, :3] = LANDMARK  # black stays black, lit or not
    ax.add_collection3d(Poly3DCollection(tris, facecolors=face, edgecolors=face, linewidths=0.15))
    _frame(ax, locations.size, view, axes=view == VIEWS[0])
    towards = locations.normals @ np.array([_camera(v) for v in VIEWS]).T  # [n, views]
    mine = VIEWS.index(view)
    facing = (towards[:, mine] > FACING) | (towards.argmax(axis=1) == mine)
    shown = [p for p in landmarks if facing[p]][:MAX_LABELS]
    lift = 0.02 * max(locations.size)
    for p in shown:
        x, y, z = locations.centres[p] + lift * locations.normals[p]
        ax.text(x, y, z, str(p), fontsize=8, color="white", ha="center", va="center", weight="bold", zorder=10,
                bbox=dict(boxstyle="round,pad=0.15", fc="black", ec="white", lw=0.6))  # fmt: skip
    for p, label, colour in ((locations.start, "S", START), (locations.goal, "G", GOAL)):
        if towards[p].argmax() != mine:
            continue
        x, y, z = locations.centres[p] + 2 * lift * locations.normals[p]
        ax.text(x, y, z, label, fontsize=11, color="white", ha="center", va="center", weight="bold", zorder=11,
                bbox=dict(boxstyle="circle,pad=0.2", fc=colour, ec="white", lw=1.0))  # fmt: skip


def _locations_caption(locations: _Locations, landmarks: list[int]) -> str:
    what = "patches of about one cell" if locations.kind == "patches" else "unit squares"
    lines = [
        f"{locations.n} {what}, each its own colour (neighbours never share one).",
        f"S: the RL start ({locations.kind[:-1] if locations.kind == 'patches' else 'square'} {locations.start}); "
        f"G: the RL goal ({locations.goal}).",
    ]
    if landmarks:
        ids = ", ".join(str(p) for p in landmarks[:30]) + (", ..." if len(landmarks) > 30 else "")
        lines.append(f"{len(landmarks)} tactile landmarks, black, labelled with their location ids: {ids}.")
    else:
        lines.append("No tactile landmarks.")
    return "\n".join(lines)


def _draw_parts(ax, pieces: list[tuple[np.ndarray, np.ndarray]], size: Sequence[float]) -> None:
    view = VIEWS[0]
    budget = max(12, MAX_FACES // max(1, len(pieces)))
    low = np.array([np.asarray(v).min(axis=0) for v, _ in pieces]).reshape(-1, 3)
    high = np.array([np.asarray(v).max(axis=0) for v, _ in pieces]).reshape(-1, 3)
    overlap = ((low[:, None] <= high[None] + 1e-6) & (low[None] <= high[:, None] + 1e-6)).all(axis=2)
    touching = np.argwhere(np.triu(overlap, k=1))  # parts whose bounding boxes meet: not one colour
    colours = _location_colours(len(pieces), touching)
    tris, base = [], []
    for (v, f), colour in zip(pieces, colours, strict=True):
        v, f, closed = _hull(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64), budget)
        t = v[f]
        t = t[_visible(_normals(t), closed, view)]
        tris.append(t)
        base.append(np.repeat(colour[None], len(t), axis=0))
    if tris:
        t = np.concatenate(tris)
        face = _shaded(np.concatenate(base), _normals(t), view)
        ax.add_collection3d(Poly3DCollection(t, facecolors=face, edgecolors=(0, 0, 0, 0.35), linewidths=0.2))
    _frame(ax, size, view)


def _draw_cells(ax, obj: Box, locations: _Locations) -> None:
    """A box's or polycube's collision boxes (one per cell; a box: one) by their outer squares."""
    view = VIEWS[0]
    if isinstance(obj, Polycube):
        cells = sorted(obj.cells)
        index = {c: i for i, c in enumerate(cells)}
        inside = [
            tuple(int(x) for x in (np.array(loc.centre) - np.array(face_normal(loc.face)) - 1) // 2)
            for loc in obj.locations
        ]
        square_cell = np.array([index[c] for c in inside])
        pairs = [
            (index[c], index[d])
            for c in cells
            for d in ((c[0] + 1, c[1], c[2]), (c[0], c[1] + 1, c[2]), (c[0], c[1], c[2] + 1))
            if d in index
        ]
        colours = _location_colours(len(cells), np.array(pairs, dtype=np.int64).reshape(-1, 2))
    else:
        square_cell = np.zeros(obj.n_locations, dtype=np.int64)
        colours = np.array([PALETTE[0]])
    surface = locations.surface
    keep = _visible(surface.normals, surface.closed, view)
    face = _shaded(colours[square_cell[surface.location[keep]]], surface.normals[keep], view)
    ax.add_collection3d(Poly3DCollection(surface.triangles[keep], facecolors=face, edgecolors=face, linewidths=0.3))
    _frame(ax, locations.size, view)


def _draw_repair(ax, locations: _Locations, original, repairs: Sequence[Any]):
    """The repair panel: distances from the file's mesh and its open edges; returns the caption
    and the colour scale of the distances (None without the file's mesh)."""
    view = VIEWS[0]
    _frame(ax, locations.size, view)
    lines = [_repair_line(r) for r in repairs]
    if original is None:
        surface = locations.surface
        keep = _visible(surface.normals, surface.closed, view)
        grey = _shaded(np.full((int(keep.sum()), 3), 0.78), surface.normals[keep], view)
        ax.add_collection3d(Poly3DCollection(surface.triangles[keep], facecolors=grey, edgecolors=grey, linewidths=0.3))
        ax.set_title("What repair changed", fontsize=12)
        if not lines:
            return "Nothing was repaired: the file's mesh is the object as it is.", None
        return "Repairs:\n" + "\n".join(lines), None
    surface = locations.surface  # the object's surface finely cut: the distances vary within a raw face
    keep = _visible(surface.normals, surface.closed, view)
    tris = surface.triangles[keep]
    _, distance, _ = trimesh.proximity.closest_point(original, surface.probes[keep])
    largest = float(distance.max()) if len(distance) else 0.0
    norm = mcolors.Normalize(vmin=0.0, vmax=max(largest, STILL))
    cmap = plt.get_cmap("plasma")
    base = np.asarray(cmap(norm(distance)))[:, :3] if largest >= STILL else np.full((len(tris), 3), 0.78)
    face = _shaded(base, surface.normals[keep], view)
    ax.computed_zorder = False  # the open edges on top, wherever they are
    ax.add_collection3d(Poly3DCollection(tris, facecolors=face, edgecolors=face, linewidths=0.3, zorder=1))
    open_edges, n_open, n_shared = _open_edges(original)
    if len(open_edges):
        ax.add_collection3d(Line3DCollection(open_edges, colors="red", linewidths=1.6, zorder=5))
    moved = f"the surface moved up to {largest:.3f} cells" if largest >= STILL else "the surface did not move"
    ax.set_title(f"What repair changed: {moved}", fontsize=12)
    head = "The file's mesh was closed."
    if len(open_edges):
        head = f"The file's mesh had {n_open} open and {n_shared} non-manifold edges (red)."
    scale = plt.cm.ScalarMappable(norm=norm, cmap=cmap) if largest >= STILL else None
    if not lines:
        return head + "\nNothing was repaired.", scale
    return head + " Repairs:\n" + "\n".join(lines), scale


def _repair_line(repair: Any) -> str:
    def get(key: str):
        return repair.get(key) if isinstance(repair, dict) else getattr(repair, key, None)

    parts = [f"{get('name')}: {get('detail') or ''}".rstrip(": ")]
    if (get("deviation") or 0.0) >= STILL:
        parts.append(f"moved up to {float(get('deviation')):.3f} cells")
    if get("volume_change") is not None:
        parts.append(f"volume {100 * float(get('volume_change')):+.1f} %")
    return "- " + "; ".join(parts)


def _open_edges(mesh: trimesh.Trimesh) -> tuple[np.ndarray, int, int]:
    """``([e, 2, 3], open, non-manifold)``: the edges of ``mesh`` (vertices merged first) that
    do not join exactly two faces: open ones (one face) and non-manifold ones (three or more)."""
    merged = mesh.copy()
    merged.merge_vertices()
    edges = merged.edges_sorted
    if len(edges) == 0:
        return np.zeros((0, 2, 3)), 0, 0
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    bad = counts != 2
    return merged.vertices[unique[bad]], int((counts == 1).sum()), int((counts > 2).sum())


def _caption(ax, text: str, width: int = CAPTION_WIDTH) -> None:
    ax.axis("off")
    lines = [w for line in text.splitlines() for w in (textwrap.wrap(line, width, subsequent_indent="  ") or [""])]
    ax.text(0.03, 0.98, "\n".join(lines[:CAPTION_LINES]), fontsize=9, va="top", ha="left", transform=ax.transAxes)
