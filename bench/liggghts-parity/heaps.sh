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
bin="${REPOSE_BIN:-$here/target/release/repose}"
out="$here/results/liggghts-parity/$name"
work="${WORK:-/tmp/repose-parity}/$name-liggghts"
mkdir -p "$out"
csv="$out/runs.csv"
[ -f "$csv" ] || echo "code,seed,angle_deg,paper_views_deg,lift_start_s,end_s" >"$csv"
physics=(--set contact.variant=liggghts --set contact.lever_arm=auto ${SETS:-})
size_max=$(awk -F= '/^size_max_m/ {v = $2; sub(/^[ \t]+/, "", v); sub(/[ \t#].*/, "", v); print v}' "$preset")
for seed in "$@"; do
  grep -q "^$code,$seed," "$csv" && continue
  if [ "$code" = repose ]; then
    row=$("$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 --json | python3 "$here/bench/liggghts-parity/row.py")
  else
    deck="$work/seed-$seed"
    if [ ! -f "$deck/post/final.dump" ]; then
      "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" --out "$deck" >/dev/null
      (cd "$deck" && stdbuf -o0 liggghts -in in.lift -log log.lammps >screen.txt 2>&1)
    fi
    lift=$(awk '/^variable tl equal [0-9]/ {print $NF}' "$deck/log.lammps" | tail -1)
    end=$(sed -n 's/.*FINAL .*time=\([0-9.e+-]*\).*/\1/p' "$deck/screen.txt" | tail -1)
    row=$("$bin" measure "$deck/post/final.dump" --size-max-m "$size_max" --json | python3 "$here/bench/liggghts-parity/row.py" "$lift" "$end")
  fi
  echo "$code,$seed,$row" >>"$csv"
  echo "$name $code seed $seed: $row"
done
