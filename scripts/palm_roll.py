"""The palm-only hand's reflex, drawn: one translation on a face and one over an edge of the cube.

For each, along the motion: the palm's touch force, how far ahead of the pad's centre its
skin's contacts reach (what the reflex reads at the pause), and the pad's pitch (its gyro,
integrated). Usage:
    python scripts/palm_roll.py [--figure docs/palm_roll.png]
"""

from __future__ import annotations

import argparse
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from haptics.objects import parse_object
from haptics.physics import PalmHands
from haptics.physics.motion import quat_matrices
from haptics.rules import actions as act
from haptics.rules.hands import HandState

SMOOTH = 10
"""Physics steps the touch force is averaged over in the figure (a sliding pad chatters: its
touch comes and goes from step to step)."""


def traces(hands: PalmHands, state: HandState) -> dict[str, np.ndarray]:
    """One forward translation from ``state``: per physics step, time (s), touch (N, and its mean
    over ``SMOOTH`` steps), how far ahead of the pad's centre, along its heading, its skin's
    contacts reach (cells; NaN where nothing presses) and its pitch (degrees)."""
    hands.place([state])
    (out,) = hands.act(np.array([act.FORWARD]))
    _, sensors = hands.readings
    s, dt, cell = hands._s, hands.config.scene.timestep, hands.cell
    rows = sensors[0, : hands.ran[0]]  # as far as it ran (a settled hold may end early)
    slots = hands.skin(rows[:, None])  # [steps, slots, data]
    # The reach along the pad's own heading, from its centre, as its frame sensors read them.
    centre, quat = rows[:, s["palm_pos"]], rows[:, s["palm_quat"]]
    heading = quat_matrices(quat)[:, :, 0]
    pressed = slots[:, :, 1] > 0
    ahead = np.einsum("kcj,kj->kc", slots[:, :, 4:7] - centre[:, None], heading)
    reach = np.where(pressed.any(axis=1), np.where(pressed, ahead, -np.inf).max(axis=1), np.nan) / cell
    pitch = np.degrees(np.cumsum(rows[:, s["palm_gyro"]][:, 1]) * dt)
    return {
        "t": np.arange(1, len(rows) + 1) * dt,
        "touch": np.convolve(rows[:, s["palm_touch"]][:, 0], np.ones(SMOOTH) / SMOOTH, mode="same"),
        "reach": reach,
        "pitch": pitch,
        "rolled": bool(hands.rolled[0]),
        "slip": out.slip,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", default="docs/palm_roll.png", help="PNG to write")
    args = parser.parse_args()
    cube = parse_object("cube")
    hands = PalmHands(cube, [()])
    face = HandState(normal=(0, 0, 1), palm=(1, 1, 4), heading=(1, 0, 0))  # the square ahead is on the face
    edge = HandState(normal=(0, 0, 1), palm=(3, 1, 4), heading=(1, 0, 0))  # the edge ahead
    runs = {"on the face": traces(hands, face), "over the edge": traces(hands, edge)}
    feel = hands._motions.feel_step * hands.config.scene.timestep
    limit = hands.config.motion.edge_reach * hands._pad_reach / hands.cell
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for (name, r), colour in zip(runs.items(), ("tab:blue", "tab:orange"), strict=True):
        label = f"{name}: {'rolled' if r['rolled'] else 'straight on'}, felt as {act.UNARTICULATED.names[r['slip']]}"
        axes[0].plot(r["t"], r["touch"], color=colour, lw=0.8, label=label)
        axes[1].plot(r["t"], r["reach"], color=colour, lw=1.2)
        axes[2].plot(r["t"], r["pitch"], color=colour, lw=1.2)
        felt = act.UNARTICULATED.names[r["slip"]]
        print(f"{name}: rolled {r['rolled']}, felt as {felt}, pitch {r['pitch'][-1]:.1f} deg")
    axes[1].axhline(limit, color="grey", ls="--", lw=0.8, label="an edge is felt below this")
    for ax in axes:
        ax.axvline(feel, color="grey", ls=":", lw=0.8)
    axes[0].set_ylabel(f"palm touch (N,\nmean of {SMOOTH} steps)")
    axes[1].set_ylabel("skin's reach ahead\nof the pad's centre (cells)")
    axes[2].set_ylabel("pitch (degrees)")
    axes[2].set_xlabel("time (s); dotted: the pause where the reflex reads the skin")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[1].legend(fontsize=8, loc="lower left")
    fig.suptitle("The palm-only hand: a translation on a face and one over the cube's edge")
    fig.tight_layout()
    fig.savefig(args.figure, dpi=110)
    print(f"figure written to {args.figure}")


if __name__ == "__main__":
    main()
