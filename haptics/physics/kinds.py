"""Which physical hand each hand name of ``haptics.rules.hands.HANDS`` is."""

from __future__ import annotations

from haptics.physics.hands import PhysicalHands
from haptics.physics.palm import PalmHands
from haptics.physics.touch import TouchHands

PHYSICAL_HANDS: dict[str, type[PhysicalHands]] = {"articulated": TouchHands, "unarticulated": PalmHands}
"""The physical hand of each hand name, on boxes and polycubes (on a curved object the
palm/finger hand is ``haptics.physics.surface.SurfaceHands``: the same controller, the curved
object's labels)."""


def physical_hands(hand: str) -> type[PhysicalHands]:
    """The physical hands of the named hand."""
    if hand not in PHYSICAL_HANDS:
        raise ValueError(f"unknown hand {hand!r}; physical hands are {', '.join(PHYSICAL_HANDS)}")
    return PHYSICAL_HANDS[hand]
