#!/usr/bin/env bash
# The fill's share alone, where LIGGGHTS' whole lift is too slow to repeat (the paper preset: about 15
# minutes a lift): Repose's lift started from LIGGGHTS' filled column and from its own, seed by seed.
#
#   bench/liggghts-parity/fill-split.sh PRESET NAME SEEDS...
#
# LIGGGHTS' column is the `post/filled.dump` of the deck heaps.sh ran for NAME and that seed when there is
# one; otherwise the deck is run only until it writes that column (its log shows the lift's start time),
# then stopped: the fill costs a few minutes where the lift costs a quarter of an hour. Rows (codes
# repose-lift-liggghts-fill and repose-lift-repose-fill, the columns of split.sh) go to
# results/liggghts-parity/NAME-split/runs.csv; rows already there are skipped.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
preset="$1"; name="$2"; shift 2
source "$here/bench/liggghts-parity/common.sh"
open_results "$here/results/liggghts-parity/$name-split"

# liggghts_column SEED: prints the path of LIGGGHTS' filled column for SEED, filling it if needed.
liggghts_column() {
  local seed="$1" full="$work/$name-liggghts/seed-$1" deck="$work/$name-liggghts-fill/seed-$1"
  if [ -f "$full/post/filled.dump" ]; then echo "$full/post/filled.dump"; return; fi
  if ! grep -qs '^variable tl equal [0-9]' "$deck/log.lammps"; then
    rm -rf "$deck"
    "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" --out "$deck" >/dev/null
    (cd "$deck" && exec liggghts -in in.lift -log log.lammps >screen.txt 2>&1) &
    local pid=$!
    until grep -qs '^variable tl equal [0-9]' "$deck/log.lammps"; do
      kill -0 "$pid" 2>/dev/null || { echo "LIGGGHTS stopped before its column (seed $seed)" >&2; exit 1; }
      sleep 2
    done
    kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  echo "$deck/post/filled.dump"
}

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
