#!/usr/bin/env bash
# The split experiment: each code's lift started from the other code's filled column, seed by seed, so that
# the fill's share and the lift's share of a difference between the two codes are measured apart.
#
#   bench/liggghts-parity/split.sh PRESET NAME SEEDS...
#
# For every seed, a 2 x 2 design, lift code x fill code, every cell restarted the same way (the column
# read back at rest, then the settle, lift and settle of the preset): Repose's lift on LIGGGHTS' column
# (`repose run --column` on LIGGGHTS' filled column for that seed: see liggghts_column in common.sh) and
# on its own (`repose run --out` writes `column.dump` as its lift starts),
# LIGGGHTS' lift on Repose's column and on its own (`repose export liggghts --column` makes a deck that
# starts from a column). Rows go to results/liggghts-parity/NAME-split/runs.csv
# (code,seed,angle_deg,paper_views_deg,lift_start_s,end_s; code repose-lift-liggghts-fill,
# repose-lift-repose-fill, liggghts-lift-repose-fill or liggghts-lift-liggghts-fill); rows already there
# are skipped.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
preset="$1"; name="$2"; shift 2
source "$here/bench/liggghts-parity/common.sh"
open_results "$here/results/liggghts-parity/$name-split"
for seed in "$@"; do
  liggghts_column=$(liggghts_column "$seed")
  run="$work/$name-repose-column/seed-$seed"
  [ -f "$run/column.dump" ] || "$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --out "$run" >/dev/null
  for fill in liggghts repose; do
    if [ "$fill" = repose ]; then column="$run/column.dump"; else column="$liggghts_column"; fi
    have "repose-lift-$fill-fill" "$seed" ||
      record "repose-lift-$fill-fill" "$seed" "$(repose_row "$seed" --column "$column")"
    have "liggghts-lift-$fill-fill" "$seed" ||
      record "liggghts-lift-$fill-fill" "$seed" \
        "$(liggghts_row "$work/$name-liggghts-on-$fill/seed-$seed" "$seed" --column "$column")"
  done
done
