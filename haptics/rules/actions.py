"""The hands' action repertoires: named, ordered sets whose size fixes every network's output."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class ActionSet:
    """An ordered, named set of actions; an action is passed around as its index."""

    names: tuple[str, ...]
    """Action names, in output-unit order."""
    inverse: tuple[int, ...]
    """``inverse[a]`` undoes action ``a`` wherever ``a`` is allowed."""

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"unknown action {name!r}; actions are {', '.join(self.names)}") from None


FORWARD, BACK, LEFT, RIGHT, ROTATE_CW, ROTATE_CCW = range(6)
BEND_FINGER, UNBEND_FINGER, UNBEND_PALM, BEND_PALM = range(6, 10)

ARTICULATED = ActionSet(
    names=(
        "forward",
        "back",
        "left",
        "right",
        "rotate_cw",
        "rotate_ccw",
        "bend_finger",
        "unbend_finger",
        "unbend_palm",
        "bend_palm",
    ),
    inverse=(BACK, FORWARD, RIGHT, LEFT, ROTATE_CCW, ROTATE_CW, UNBEND_FINGER, BEND_FINGER, BEND_PALM, UNBEND_PALM),
)
"""The ten actions of the palm/finger hand (docs/model.md section 3)."""

UNARTICULATED = ActionSet(names=ARTICULATED.names[:6], inverse=ARTICULATED.inverse[:6])
"""The palm-only hand of Yan et al. 2018: four translations and two rotations."""
