"""The command line's argument types: whole numbers and reals in their ranges, each with its
``bounds`` (for the parser's messages, and for the tests that draw arguments from the parser)."""

from __future__ import annotations

import argparse
import math

MAX_COUNT = 10_000_000
"""The largest count of steps, epochs, tries or actions one option takes."""
MAX_SEEDS = 10_000
MAX_SEED = 2**32 - 1
"""numpy's largest seed."""
MAX_SEED_STEPS = 200_000_000
"""Seeds x steps (held-out ones included) one exploration may take: its per-step records must
fit in memory (a few GB at this size)."""


def readable(value: int) -> str:
    """A large whole number as people read it: 10 000 000."""
    return f"{value:,}".replace(",", " ")


def whole_in(text: str, minimum: int, maximum: int = MAX_COUNT) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
    if value > maximum:
        raise argparse.ArgumentTypeError(f"must be at most {readable(maximum)}, got {readable(value)}")
    return value


def count_in(minimum: int, maximum: int):
    """A parser type: a whole number in [minimum, maximum] (``bounds`` says which, for tests)."""

    def parse(text: str) -> int:
        return whole_in(text, minimum, maximum)

    parse.__name__ = f"whole number in [{minimum}, {maximum}]"
    parse.bounds = (minimum, maximum)
    return parse


positive_count = count_in(1, MAX_COUNT)
non_negative_count = count_in(0, MAX_COUNT)
seed_number = count_in(0, MAX_SEED)


def real_in(low: float, high: float, low_open: bool = False, high_open: bool = False):
    """A parser type: a finite number in the interval from ``low`` to ``high`` (open ends as said)."""
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        below = value <= low if low_open else value < low
        above = value >= high if high_open else value > high
        if not math.isfinite(value) or below or above:
            raise argparse.ArgumentTypeError(f"must be a number in {interval}, got {text}")
        return value

    parse.__name__ = f"number in {interval}"
    parse.bounds = (low, high)
    return parse


def landmark_count(text: str) -> int | str:
    return "all" if text.strip().lower() == "all" else whole_in(text, 0, 100_000)


landmark_count.bounds = (0, 100_000)
