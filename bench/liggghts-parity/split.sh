#!/usr/bin/env bash
# The split experiment: each code's lift started from the other code's filled column, seed by seed, so that
# the fill's share and the lift's share of a difference between the two codes are measured apart.
#
#   bench/liggghts-parity/split.sh PRESET NAME SEEDS...
#
# For every seed: Repose's lift on LIGGGHTS' column (`repose run --column` on the `post/filled.dump` of
# the LIGGGHTS deck that bench/liggghts-parity/heaps.sh ran for NAME and that seed), and LIGGGHTS' lift on
# Repose's column (`repose run --out` writes `column.dump` as its lift starts; `repose export liggghts
# --column` makes a deck that starts from it). Rows go to results/liggghts-parity/NAME-split/runs.csv
# (code,seed,angle_deg,paper_views_deg,lift_start_s,end_s; code repose-lift-liggghts-fill or
# liggghts-lift-repose-fill); seeds already there are skipped.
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
  code=liggghts-lift-repose-fill
  if ! grep -q "^$code,$seed," "$csv"; then
    run="$work/$name-repose-column/seed-$seed"
    deck="$work/$name-liggghts-on-repose/seed-$seed"
    [ -f "$run/column.dump" ] || "$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --out "$run" >/dev/null
    if [ ! -f "$deck/post/final.dump" ]; then
      "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" --column "$run/column.dump" --out "$deck" >/dev/null
      (cd "$deck" && stdbuf -o0 liggghts -in in.lift -log log.lammps >screen.txt 2>&1)
    fi
    lift=$(awk '/^variable tl equal [0-9]/ {print $NF}' "$deck/log.lammps" | tail -1)
    end=$(sed -n 's/.*FINAL .*time=\([0-9.e+-]*\).*/\1/p' "$deck/screen.txt" | tail -1)
    row=$("$bin" measure "$deck/post/final.dump" --size-max-m "$size_max" --json \
      | python3 "$here/bench/liggghts-parity/row.py" "$lift" "$end")
    echo "$code,$seed,$row" >>"$csv"; echo "$name $code seed $seed: $row"
  fi
done
