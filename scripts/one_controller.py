"""Experiment: the curved objects' sensing controller (``haptics.physics.surface.SurfaceHands``)
run on a box, against the reference rules: what one controller for boxes and curved objects
would take (issue 18; docs/decisions.md, "One controller for boxes and curved objects").

The controller runs on the box's own scene and ground-truth labels (``PhysicalHands``'), placed
at the rules' nominal poses. ``--rules none`` runs it as it is; ``--rules sensed`` adds three
rules, each read from the skin:

- a hand whose palm does not touch where it is put down settles with the stiff servo;
- a slide whose skin feels nothing holds its plane with the stiff servo from there on;
- where the skin feels a face in the commanded plane (pressure spread over the pad, normal within
  ``DEADBAND`` of the command) no correction is made, the hold is stiff and the commanded pose
  after the action is the plan (dead reckoning).

The first rule is given here by the experimenter, who knows which states hang the palm in the
air (``palm_over``). Prints pair agreement and the agreement of a uniformly random walk, with
the disagreements counted by action and state kind. Usage:
    python scripts/one_controller.py [--object cube] [--rules none|sensed] [--walk 3000] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
from collections import Counter

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from haptics.objects import parse_object
from haptics.physics import surface as sf
from haptics.physics.check import Agreement, _expected, _got
from haptics.physics.hands import PhysicalHands
from haptics.physics.motion import quat_matrices
from haptics.rules.hands import ArticulatedRules
from haptics.rules.table import compile_rules

DEADBAND = np.deg2rad(2.0)
"""How far the felt normal may turn from the commanded one for the skin to feel the commanded face."""


class BoxSurfaceHands(sf.SurfaceHands):
    """The sensing controller on a box: ``SurfaceHands`` without its mesh (the box's scene and
    labels), and with ``sensed`` the three rules of the module."""

    def __init__(self, obj, landmarks, sensed: bool):
        PhysicalHands.__init__(self, obj, landmarks)  # the box's scene, sensors and labels
        self._controller()  # the curved controller's scenes and timing, without the mesh
        self.sensed = sensed
        self.in_air = np.zeros(len(self.models), bool)
        """Hands the experimenter puts down with the palm in the air (the first rule)."""

    _square_at = PhysicalHands._square_at  # the box's labels

    def _settling(self, b):
        if self.sensed and self.in_air[b]:
            return self.models[b], self.config.motion.press
        return super()._settling(b)

    def _plan(self, rows, actions):
        out = super()._plan(rows, actions)
        self._stiff = np.zeros(len(rows), bool)
        return out

    def _models(self, rows, acts, step):
        at = np.searchsorted(self._rows, rows)
        soft = super()._models(rows, acts, step)
        return [self.models[b] if self._stiff[i] else m for m, i, b in zip(soft, at, rows, strict=True)]

    def _on_plan_face(self, sensed, quats):
        force, _, normal, spread = self.sensed_surface(sensed)
        commanded = quat_matrices(quats)[:, :, 2]
        aligned = np.einsum("kj,kj->k", normal, commanded) >= np.cos(DEADBAND)
        return (force > self.config.motion.touch_threshold) & (spread >= sf.FLAT_SPREAD * self.cell) & aligned

    def _lock(self, idx, step):
        """From ``step`` on, these hands hold their plane with the stiff servo."""
        for i in np.asarray(idx).tolist():
            if not self._stiff[i]:
                self._walking[i], self._stiff[i] = False, True
                self._ctrl_now[i, step:, 2] += self._deeper
                self._targets_now[i, step:, 2] += self._deeper

    def _steer(self, live, rows, acts, step, sensed, state):
        if not self.sensed or step >= self.n_steps:
            return super()._steer(live, rows, acts, step, sensed, state)
        skin = sensed[:, -sf.SKIN_STEPS :]
        walking = self._walking[live]
        if walking.any():  # nothing felt: hold the plane
            force, _, _, _ = self.sensed_surface(skin[walking])
            self._lock(live[walking][force <= self.config.motion.touch_threshold], step)
        turning = self._turning[live] & ~self._stiff[live]
        if turning.any() and step == self._n_early:
            self._lock(
                live[turning][self._on_plan_face(skin[turning], self._ctrl_now[live[turning], step - 1, 10:14])], step
            )
        walking = self._walking[live]
        if not walking.any():
            return super()._steer(live, rows, acts, step, sensed, state)
        face = live[walking][self._on_plan_face(skin[walking], self._ctrl_now[live[walking], step - 1, 10:14])]
        if step == self._walk_cuts[-1]:
            self._lock(face, step)
        self._walking[face] = False  # no correction on the commanded face
        super()._steer(live, rows, acts, step, sensed, state)
        self._walking[face] = ~self._stiff[face]

    def _pose_after(self, b, planned, i):
        if i is not None and self.sensed and self._stiff[i]:
            return planned
        return super()._pose_after(b, planned, i)


def count(result: Agreement, table) -> list:
    keys = (
        (d.action, table.kind[d.state], d.expected["allowed"], d.got["allowed"], d.got.get("reason"))
        for d in result.disagreements
    )
    return Counter(keys).most_common(8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="cube")
    parser.add_argument("--rules", choices=("none", "sensed"), default="sensed")
    parser.add_argument("--walk", type=int, default=3000, help="actions of the random walk (default 3000)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    obj = parse_object(args.object)
    table = compile_rules(ArticulatedRules(obj))
    index = {st: i for i, st in enumerate(table.states)}
    every = tuple(range(obj.n_locations))
    in_air = np.array([k == "palm_over" for k in table.kind])
    sensed = args.rules == "sensed"
    hands = BoxSurfaceHands(obj, [every] * table.n_states, sensed)
    hands.in_air[:] = in_air
    pairs = Agreement()
    for a in range(len(table.actions)):
        hands.place(list(table.states))
        for s, out in enumerate(hands.act(np.full(table.n_states, a))):
            pairs.add(_expected(table, s, a), _got(table, index, out), s, table.actions.names[a])
    print(f"{obj.name}, rules {args.rules}: pairs {pairs.agree} of {pairs.n} agree; {count(pairs, table)}")
    walker = BoxSurfaceHands(obj, [every], sensed)
    rng = np.random.default_rng(args.seed)
    s = table.start
    walker.in_air[0] = in_air[s]
    walker.place([table.states[s]])
    walk = Agreement()
    for _ in range(args.walk):
        a = int(rng.integers(len(table.actions)))
        (out,) = walker.act(np.array([a]))
        got = _got(table, index, out)
        walk.add(_expected(table, s, a), got, s, table.actions.names[a])
        if got["state"] >= 0:
            s = got["state"]
        else:
            walker.in_air[0] = in_air[s]
            walker.place([table.states[s]])
    print(f"{obj.name}, rules {args.rules}: walk {walk.agree} of {walk.n} agree; {count(walk, table)}")


if __name__ == "__main__":
    main()
