"""Recordings read back with rerun's own reader: what ``haptics plot`` draws."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import rerun.chunk as rc

from haptics.recording.recorder import BadRecordingPath


def _index_of(batch, timelines: tuple[str, ...]) -> tuple[str, np.ndarray] | None:
    for name in timelines:
        if name in batch.schema.names:
            return name, batch.column(name).to_numpy(zero_copy_only=False).astype(np.int64)
    return None


_SCENE = {
    "/world/object": ("Mesh3D:vertex_positions", "Mesh3D:triangle_indices"),
    "/world/hand/palm": ("Boxes3D:half_sizes", "Transform3D:translation", "Transform3D:quaternion"),
    "/world/hand/finger": ("Boxes3D:half_sizes", "Transform3D:translation", "Transform3D:quaternion"),
    "/world/contacts": ("Points3D:positions",),
    "/world/contacts/forces": ("Arrows3D:origins", "Arrows3D:vectors"),
}


def _scene_rows(entity: str, batch, scene: dict, last_step: dict[str, int]) -> None:
    """Keep the static geometry and the last recorded row of the hand and contacts."""
    if entity not in _SCENE:
        return
    names = batch.schema.names
    steps = batch.column("step").to_numpy() if "step" in names else None
    for component in _SCENE[entity]:
        if component not in names:
            continue
        rows = batch.column(component).to_pylist()
        if steps is None:  # static
            scene[(entity, component)] = np.asarray(rows[-1], dtype=np.float64)
            continue
        k = int(np.argmax(steps))
        if int(steps[k]) >= last_step.get(entity + component, -1):
            last_step[entity + component] = int(steps[k])
            scene[(entity, component)] = np.asarray(rows[k], dtype=np.float64)


def read_recording(path: Path) -> dict:
    """What ``haptics plot`` draws, read back from a recording with rerun's own reader:
    ``series`` {entity: (timeline, index, values)}, the last ``hit_map`` and ``unit_location``,
    and the ``command`` that made it. Raises ``BadRecordingPath`` for a file it cannot read."""
    path = Path(path)
    if not path.is_file():
        raise BadRecordingPath(f"{path}: no such recording")
    try:
        with warnings.catch_warnings():  # a file with no footer (a killed run's) still reads: no need to say
            warnings.filterwarnings("ignore", message=".*no footer.*")
            chunks = list(rc.RrdReader(str(path)).stream())
    except Exception as e:  # rerun raises its own error types for files it cannot decode
        raise BadRecordingPath(f"{path}: not a readable rerun recording ({e})") from e
    series: dict[str, list] = {}
    latest: dict[str, tuple[int, object]] = {}
    command = None
    scene: dict = {}
    last_step: dict[str, int] = {}
    for ch in chunks:
        batch = ch.to_record_batch()
        entity = ch.entity_path
        names = batch.schema.names
        _scene_rows(entity, batch, scene, last_step)
        if entity == "/__properties/run" and "command" in " ".join(names):
            column = next(n for n in names if n.endswith("command"))
            command = batch.column(column).to_pylist()[0]
            command = command[0] if isinstance(command, list) else command
        if "Scalars:scalars" in names:
            index = _index_of(batch, ("step", "epoch"))
            if index is not None:
                values = np.array([v[0] for v in batch.column("Scalars:scalars").to_pylist()], dtype=np.float64)
                series.setdefault(entity, []).append((index[0], index[1], values))
        for component, fmt in (("DepthImage:buffer", "DepthImage:format"), ("Image:buffer", None)):
            if component in names and entity in ("/msom/hit_map", "/msom/unit_location"):
                index = _index_of(batch, ("step",))
                rows = batch.column(component).to_pylist()
                formats = batch.column(fmt).to_pylist() if fmt in names else [None] * len(rows)
                for k, row in enumerate(rows):
                    step = int(index[1][k]) if index else -1
                    if entity not in latest or step >= latest[entity][0]:
                        latest[entity] = (step, row, formats[k])
    out = {"command": command, "series": {}, "hit_map": None, "unit_location": None, "scene": scene}
    for entity, parts in series.items():
        timeline = parts[0][0]
        x = np.concatenate([p[1] for p in parts])
        y = np.concatenate([p[2] for p in parts])
        order = np.argsort(x, kind="stable")
        out["series"][entity.lstrip("/")] = (timeline, x[order], y[order])
    if "/msom/hit_map" in latest:  # a float32 image, a row per location: back to [units, locations]
        _, buffer, fmt = latest["/msom/hit_map"]
        fmt = fmt[0] if isinstance(fmt, list) else fmt
        pixels = np.frombuffer(bytes(buffer[0]), dtype=np.float32).reshape(fmt["height"], fmt["width"])
        out["hit_map"] = pixels.T.astype(np.float64)
    if "/msom/unit_location" in latest:
        pixels = np.asarray(latest["/msom/unit_location"][1][0], dtype=np.uint8)
        side = math.isqrt(len(pixels) // 3)
        out["unit_location"] = pixels.reshape(side, side, 3)
    return out
