"""Open a recording in the real rerun viewer, headless, and save what a person would see.

Starts ``rerun --headless`` (the native viewer, no window; it renders with software Vulkan:
Debian's ``mesa-vulkan-drivers`` and ``libvulkan1``), opens RECORDING on its own stored
layout, and for each ``--at`` step (default: the first and the last) writes a PNG of the whole
viewer and one of each view, untouched: the camera where the layout puts it.

Usage:
    python scripts/viewer_snapshot.py RECORDING --out DIR [--at STEP ...] [--timeline step]

Writes ``DIR/STEM-at-STEP.png`` (the whole viewer) and ``DIR/STEM-at-STEP-VIEW.png`` (each
view, named after the view), and prints each path.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

SETTLE_S = 4.0
"""Seconds given to the viewer to load and draw after opening a file or moving its time."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def snapshot(path: Path, out: Path, at: list[int] | None, timeline: str, size: str) -> list[Path]:
    from rerun.experimental import ViewerClient

    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    port = free_port()
    viewer = subprocess.Popen(
        [rerun, "--headless", "--bind", "127.0.0.1", "--port", str(port), "--window-size", size],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # ``rerun`` starts the viewer as a child: stop the whole group
    )
    written: list[Path] = []
    try:
        client = None
        for _ in range(60):
            try:
                client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                client.get_state()
                break
            except Exception as e:  # not up yet
                if viewer.poll() is not None:
                    said = viewer.stderr.read().decode()[-500:]
                    raise SystemExit(f"viewer_snapshot: the viewer exited: {said}") from e
                time.sleep(0.5)
        else:
            raise SystemExit("viewer_snapshot: the viewer did not start within 30 s")
        client.open(str(path.resolve()))
        state = _loaded(client)
        for view in state.views:  # what the viewer could not draw, in its own words
            for report in view.reports:
                print(f"viewer_snapshot: view {view.name!r}: {report.severity}: {report.summary}", file=sys.stderr)
        steps = at if at else _first_and_last(state, timeline)
        out.mkdir(parents=True, exist_ok=True)
        for step in steps:
            client.set_time(timeline, sequence=step, play_state="paused")
            time.sleep(SETTLE_S)
            whole = out / f"{path.stem}-at-{step}.png"
            client.save_screenshot(str(whole))
            written.append(whole)
            for view_id, name in _views(client):
                file = out / f"{path.stem}-at-{step}-{_slug(name)}.png"
                client.save_screenshot(str(file), view_id=view_id)
                written.append(file)
    finally:
        _stop(viewer)
    return written


def _stop(viewer: subprocess.Popen) -> None:
    """End the viewer and every process it started."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(viewer.pid, sig)
        except ProcessLookupError:
            return
        try:
            viewer.wait(10)
            return
        except subprocess.TimeoutExpired:
            continue


def _loaded(client, timeout: float = 60.0):
    """The viewer's state once the file has loaded, and the viewer has had time to draw it."""
    end = time.monotonic() + timeout
    state = client.get_state()
    while state.loading and time.monotonic() < end:
        time.sleep(0.5)
        state = client.get_state()
    time.sleep(SETTLE_S)
    return client.get_state()


def _first_and_last(state, timeline: str) -> list[int]:
    for recording in state.recordings:
        for line in recording.timelines:
            if line.name == timeline and line.start is not None and line.end is not None:
                return [int(line.start), int(line.end)]
    raise SystemExit(f"viewer_snapshot: the recording has no timeline {timeline!r}")


def _views(client) -> list[tuple[str, str]]:
    """The (id, name) of each view the viewer shows."""
    return [(str(v.view_id), v.name or v.view_class) for v in client.get_state().views if v.visible]


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "view"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    parser.add_argument("--at", type=int, nargs="+", help="steps to show (default: the first and the last)")
    parser.add_argument("--timeline", default="step")
    parser.add_argument("--window-size", default="1600x1000")
    args = parser.parse_args()
    if not args.recording.is_file():
        parser.error(f"{args.recording}: no such recording")
    for file in snapshot(args.recording, args.out, args.at, args.timeline, args.window_size):
        print(file)


if __name__ == "__main__":
    main()
