#!/usr/bin/env bash
# Side-by-side engine benchmark: LIGGGHTS-PUBLIC 3.8 (Debian package) and Repose on the identical bed
# (3500 coal spheres r = 6 mm, five steel walls, paper materials, dt = 1e-5 s, 70000 settling steps, then
# 20000 timed steps), with 1 and 2 processes/threads, in alternation, REPEATS times each.
# Prints ns per particle-step for both codes and the ratio Repose / LIGGGHTS (lower is better).
#
# usage: bench/compare-liggghts.sh [REPEATS]      (not part of the test suite; takes several minutes)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
peer="${PEER:-$here/../shared/peers/liggghts}"
reps="${1:-1}"
work="${TMPDIR:-/tmp}/repose-vs-liggghts"
mkdir -p "$work"

if ! command -v liggghts >/dev/null 2>&1; then
  echo "installing liggghts (Debian package)..." >&2
  apt-get update -qq && apt-get install -y -qq --no-install-recommends liggghts >/dev/null
fi
(cd "$here" && cargo build --release -q)
repose="$here/target/release/repose"

cp "$peer"/in.bench_settle "$peer"/in.bench_run "$peer"/bench_common.inc "$peer"/materials.inc "$work"/
cd "$work"
if [ ! -f bench.restart ]; then
  echo "settling the LIGGGHTS bed (70000 steps)..." >&2
  stdbuf -o0 liggghts -in in.bench_settle -log log.settle > screen.settle 2>&1
fi

# Wall time of LIGGGHTS' timed run, from its "Loop time of T on P procs for N steps" line after PHASE bench.
liggghts_ns() {
  local np="$1" log="log.np$1"
  if [ "$np" = 1 ]; then
    stdbuf -o0 liggghts -in in.bench_run -log "$log" > "screen.np$np" 2>&1
  else
    mpirun --allow-run-as-root -np "$np" liggghts -in in.bench_run -log "$log" > "screen.np$np" 2>&1
  fi
  awk '/PHASE bench/ {on=1} on && /^Loop time of/ {print $4 * 1e9 / ($9 * 3500); exit}' "$log"
}

repose_ns() {
  "$repose" bench --threads "$1" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ns_per_sphere_step"])'
}

printf "%-4s %-7s %14s %14s %8s\n" run threads liggghts_ns repose_ns ratio
for r in $(seq 1 "$reps"); do
  for np in 1 2; do
    l=$(liggghts_ns "$np")
    p=$(repose_ns "$np")
    ratio=$(python3 -c "print(f'{$p / $l:.3f}')")
    printf "%-4s %-7s %14.1f %14.1f %8s\n" "$r" "$np" "$l" "$p" "$ratio"
  done
done
