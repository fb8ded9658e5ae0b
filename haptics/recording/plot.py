"""A PNG summary of a recording for people without the viewer (``haptics plot``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from haptics.recording.readback import read_recording
from haptics.recording.recorder import BadRecordingPath
from haptics.recording.scene import FACE_COLOURS


def _rotation(xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _draw_scene(ax, scene: dict) -> None:
    """The object, the hand at its last recorded pose, and the last contacts with their forces."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    vertices = scene[("/world/object", "Mesh3D:vertex_positions")].reshape(-1, 3)
    faces = scene[("/world/object", "Mesh3D:triangle_indices")].reshape(-1, 3).astype(int)
    ax.add_collection3d(
        Poly3DCollection(vertices[faces], facecolor=(0.75, 0.75, 0.8, 0.35), edgecolor=(0.4, 0.4, 0.45, 0.3))
    )
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    quads = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    for part, colour in (("palm", (0.35, 0.35, 0.4, 0.9)), ("finger", (0.55, 0.55, 0.6, 0.9))):
        entity = f"/world/hand/{part}"
        if (entity, "Transform3D:translation") not in scene:
            continue
        half = scene[(entity, "Boxes3D:half_sizes")].reshape(-1, 3)[0]
        rot = _rotation(scene[(entity, "Transform3D:quaternion")].reshape(4))
        corners = (signs * half) @ rot.T + scene[(entity, "Transform3D:translation")].reshape(3)
        ax.add_collection3d(Poly3DCollection([corners[q] for q in quads], facecolor=colour, edgecolor="k", lw=0.3))
    if ("/world/contacts/forces", "Arrows3D:vectors") in scene:
        origins = scene[("/world/contacts/forces", "Arrows3D:origins")].reshape(-1, 3)
        vectors = scene[("/world/contacts/forces", "Arrows3D:vectors")].reshape(-1, 3)
        ax.scatter(*origins.T, color="red", s=8)
        ax.quiver(*origins.T, *(vectors * 5).T, color="red", lw=1)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, span = (lo + hi) / 2, (hi - lo).max() * 0.8
    ax.set(xlim=(centre[0] - span, centre[0] + span), ylim=(centre[1] - span, centre[1] + span))
    ax.set(zlim=(centre[2] - span, centre[2] + span), title="hand and object (last step)")
    ax.set_axis_off()


def plot_recording(path: Path, out: Path) -> Path:
    """A PNG summary of a recording for people without the viewer: the hit map, the
    unit-location map and the P_max / D_geodesic curves, for ``reach`` the attempts and reward per
    epoch, for ``identify`` the recorded trial's belief over objects."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    data = read_recording(path)
    series = data["series"]
    panels = []
    if ("/world/object", "Mesh3D:vertex_positions") in data["scene"]:
        panels.append("scene")
    if data["hit_map"] is not None:
        panels.append("hit_map")
    if data["unit_location"] is not None:
        panels.append("unit_location")
    panels += [name for name in ("p_max", "d_geodesic") if any(k.startswith(f"metrics/{name}/") for k in series)]
    panels += [name for name in ("attempts", "reward") if any(k.startswith(f"reach/{name}/") for k in series)]
    panels += ["belief"] if any(k.startswith("identify/belief/") for k in series) else []
    if not panels:
        raise BadRecordingPath(f"{path}: holds nothing to plot (no hit map, no curves)")
    fig = plt.figure(figsize=(4.6 * len(panels), 4.0))
    for i, panel in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d" if panel == "scene" else None)
        if panel == "scene":
            _draw_scene(ax, data["scene"])
        elif panel == "hit_map":
            im = ax.imshow(data["hit_map"], aspect="auto", interpolation="nearest", cmap="viridis")
            ax.set(title="hit map", xlabel="location", ylabel="unit (of the learner)")
            fig.colorbar(im, ax=ax, label="hits")
        elif panel == "unit_location":
            ax.imshow(data["unit_location"], interpolation="nearest")
            ax.set(title="each unit's most probable location", xticks=[], yticks=[])
            handles = [Patch(color=np.array(c) / 255, label=f) for f, c in FACE_COLOURS.items()]
            handles.append(Patch(color="black", label="no hits"))
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, title="face")
        elif panel == "belief":
            for key, (_, x, y) in sorted(series.items()):
                if key.startswith("identify/belief/"):
                    ax.plot(x + 1, y, lw=1.2, label=key.rsplit("/", 1)[1])
            ax.set(title="belief over objects (the recorded trial)", xlabel="tries", ylim=(-0.02, 1.02))
            ax.legend(fontsize=7, ncol=2)
            ax.grid(alpha=0.3)
        else:
            group = "metrics" if panel in ("p_max", "d_geodesic") else "reach"
            for key, (timeline, x, y) in sorted(series.items()):
                if key.startswith(f"{group}/{panel}/"):
                    who = key.rsplit("/", 1)[1]
                    hand = series.get(f"{group}/{panel}/hand")
                    if who == "mean" and hand is not None and np.array_equal(hand[2], y):
                        continue  # one seed: the mean is the hand's own curve
                    style = "--" if who in ("chance", "optimum") else "-"
                    ax.plot(x, y, style, lw=1.2, label=who)
                    ax.set_xlabel(timeline)
            titles = {
                "p_max": "P_max (sliding window)",
                "d_geodesic": "D_geodesic (sliding window)",
                "attempts": "attempts per epoch (median over seeds)",
                "reward": "reward per epoch (median over seeds)",
            }
            ax.set_title(titles[panel])
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{Path(path).name}" + (f" (haptics {data['command']})" if data["command"] else ""))
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
