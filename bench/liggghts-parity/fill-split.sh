#!/usr/bin/env bash
# The fill's share alone, where LIGGGHTS' whole lift is too slow to repeat (the paper preset: about 15
# minutes a lift): Repose's lift started from LIGGGHTS' filled column and from its own, seed by seed.
#
#   bench/liggghts-parity/fill-split.sh PRESET NAME SEEDS...
#
# LIGGGHTS' column comes from liggghts_column in common.sh (a fill-only deck unless heaps.sh ran the
# whole lift for that seed). Rows (codes
# repose-lift-liggghts-fill and repose-lift-repose-fill, the columns of split.sh) go to
# results/liggghts-parity/NAME-split/runs.csv; rows already there are skipped.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
preset="$1"; name="$2"; shift 2
source "$here/bench/liggghts-parity/common.sh"
open_results "$here/results/liggghts-parity/$name-split"

for seed in "$@"; do
  if ! have repose-lift-liggghts-fill "$seed"; then
    column=$(liggghts_column "$seed")
    record repose-lift-liggghts-fill "$seed" "$(repose_row "$seed" --column "$column")"
  fi
  if ! have repose-lift-repose-fill "$seed"; then
    run="$work/$name-repose-column/seed-$seed"
    [ -f "$run/column.dump" ] || "$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --out "$run" >/dev/null
    record repose-lift-repose-fill "$seed" "$(repose_row "$seed" --column "$run/column.dump")"
  fi
done
