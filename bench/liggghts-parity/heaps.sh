#!/usr/bin/env bash
# Heap-level parity: the same preset and physics (Repose's LIGGGHTS variant, lever arm R*) in both codes,
# seed by seed, each heap measured by `repose measure` with the same imaging.
#
#   bench/liggghts-parity/heaps.sh PRESET NAME CODE SEEDS...     CODE = repose | liggghts
#
# Appends one row per finished seed to results/liggghts-parity/NAME/runs.csv (code, seed, angle_deg,
# paper_views_deg, lift_start_s, end_s) and skips seeds already there, so a killed run resumes. LIGGGHTS
# decks and dumps go to $WORK/NAME-liggghts/seed-S (default WORK: /tmp/repose-parity); a deck whose
# post/final.dump exists is measured, not run again. Extra preset overrides: SETS="--set k=v ...".
# bench/liggghts-parity/summarize.py writes the table.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
preset="$1"; name="$2"; code="$3"; shift 3
source "$here/bench/liggghts-parity/common.sh"
open_results "$here/results/liggghts-parity/$name"
for seed in "$@"; do
  have "$code" "$seed" && continue
  if [ "$code" = repose ]; then
    row=$(repose_row "$seed")
  else
    row=$(liggghts_row "$work/$name-liggghts/seed-$seed" "$seed")
  fi
  record "$code" "$seed" "$row"
done
