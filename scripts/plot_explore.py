"""Plot ``haptics explore --out`` results against the number of landmarks (Figures 3 and 4).

Usage: python scripts/plot_explore.py OUT.png RESULT.json [RESULT.json ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from studies.figures import landmark_figure


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    summaries = [json.loads(Path(p).read_text()) for p in argv[1:]]
    print(landmark_figure(summaries, Path(argv[0])))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
