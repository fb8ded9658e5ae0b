"""Progress bars on stderr, so that stdout stays clean for results and JSON."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

from tqdm import tqdm


@contextlib.contextmanager
def progress_bar(
    total: int | None, desc: str, enabled: bool = True, unit: str = "step"
) -> Iterator[Callable[[int], None]]:
    """A bar of ``total`` units (None: a count without an end), closed however the block ends;
    yields ``update(n)``."""
    bar = tqdm(total=total, desc=desc, unit=unit, disable=not enabled or None, file=sys.stderr, leave=False)
    try:
        yield bar.update
    finally:
        bar.close()


def note(message: str) -> None:
    """A line on stderr that does not break a bar."""
    tqdm.write(message, file=sys.stderr)
