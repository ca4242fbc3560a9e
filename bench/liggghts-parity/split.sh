#!/usr/bin/env bash
# The split experiment: each code's lift started from the other code's filled column, seed by seed, so that
# the fill's share and the lift's share of a difference between the two codes are measured apart.
#
#   bench/liggghts-parity/split.sh PRESET NAME SEEDS...
#
# For every seed, a 2 x 2 design, lift code x fill code, every cell restarted the same way (the column
# read back at rest, then the settle, lift and settle of the preset): Repose's lift on LIGGGHTS' column
# (`repose run --column` on the `post/filled.dump` of the LIGGGHTS deck that bench/liggghts-parity/heaps.sh
# ran for NAME and that seed) and on its own (`repose run --out` writes `column.dump` as its lift starts),
# LIGGGHTS' lift on Repose's column and on its own (`repose export liggghts --column` makes a deck that
# starts from a column). Rows go to results/liggghts-parity/NAME-split/runs.csv
# (code,seed,angle_deg,paper_views_deg,lift_start_s,end_s; code repose-lift-liggghts-fill,
# repose-lift-repose-fill, liggghts-lift-repose-fill or liggghts-lift-liggghts-fill); rows already there
# are skipped.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
preset="$1"; name="$2"; shift 2
bin="${REPOSE_BIN:-$here/target/release/repose}"
out="$here/results/liggghts-parity/$name-split"
work="${WORK:-/tmp/repose-parity}"
mkdir -p "$out"
csv="$out/runs.csv"
[ -f "$csv" ] || echo "code,seed,angle_deg,paper_views_deg,lift_start_s,end_s" >"$csv"
physics=(--set contact.variant=liggghts --set contact.lever_arm=auto ${SETS:-})
size_max=$(awk -F= '/^size_max_m/ {v = $2; sub(/^[ \t]+/, "", v); sub(/[ \t#].*/, "", v); print v}' "$preset")
for seed in "$@"; do
  code=repose-lift-liggghts-fill
  if ! grep -q "^$code,$seed," "$csv"; then
    column="$work/$name-liggghts/seed-$seed/post/filled.dump"
    [ -f "$column" ] || { echo "no LIGGGHTS column $column: run heaps.sh $name liggghts first" >&2; exit 1; }
    row=$("$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --column "$column" --json \
      | python3 "$here/bench/liggghts-parity/row.py")
    echo "$code,$seed,$row" >>"$csv"; echo "$name $code seed $seed: $row"
  fi
  run="$work/$name-repose-column/seed-$seed"
  [ -f "$run/column.dump" ] || "$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --out "$run" >/dev/null
  code=repose-lift-repose-fill
  if ! grep -q "^$code,$seed," "$csv"; then
    row=$("$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --column "$run/column.dump" --json \
      | python3 "$here/bench/liggghts-parity/row.py")
    echo "$code,$seed,$row" >>"$csv"; echo "$name $code seed $seed: $row"
  fi
  for fill in repose liggghts; do
    code=liggghts-lift-$fill-fill
    grep -q "^$code,$seed," "$csv" && continue
    if [ "$fill" = repose ]; then column="$run/column.dump"; else column="$work/$name-liggghts/seed-$seed/post/filled.dump"; fi
    deck="$work/$name-liggghts-on-$fill/seed-$seed"
    if [ ! -f "$deck/post/final.dump" ]; then
      "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" --column "$column" --out "$deck" >/dev/null
      (cd "$deck" && stdbuf -o0 liggghts -in in.lift -log log.lammps >screen.txt 2>&1)
    fi
    lift=$(awk '/^variable tl equal [0-9]/ {print $NF}' "$deck/log.lammps" | tail -1)
    end=$(sed -n 's/.*FINAL .*time=\([0-9.e+-]*\).*/\1/p' "$deck/screen.txt" | tail -1)
    row=$("$bin" measure "$deck/post/final.dump" --size-max-m "$size_max" --json \
      | python3 "$here/bench/liggghts-parity/row.py" "$lift" "$end")
    echo "$code,$seed,$row" >>"$csv"; echo "$name $code seed $seed: $row"
  done
done
