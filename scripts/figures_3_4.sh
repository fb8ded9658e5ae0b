#!/usr/bin/env bash
# The paper's Figures 3 and 4 on the reference world: P_max and D_geodesic against landmarks,
# cube and cuboid, articulated and unarticulated hand, 30 seeds each, two runs at a time.
# Usage: scripts/figures_3_4.sh [OUT_DIR] [STEPS]; then scripts/summarize_explore.py OUT_DIR/*.json
set -euo pipefail
out=${1:-runs/figures_3_4}
steps=${2:-20000}
haptics=${HAPTICS:-.venv/bin/haptics}
mkdir -p "$out"
jobs=()
for object in cube cuboid; do
  for k in 0 4 12 all; do jobs+=("$object articulated $k"); done
  for k in 0 4; do jobs+=("$object unarticulated $k"); done
done
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 bash -c '
  f="'"$out"'/$0-$1-k$2.json"
  [ -s "$f" ] || '"$haptics"' explore --object "$0" --hand "$1" --landmarks "$2" --seeds 30 --steps '"$steps"' --quiet --out "$f" > /dev/null
  echo "done $f"'
