#!/usr/bin/env bash
# Two builds of Repose side by side: `repose bench` with 1 and 2 threads in alternation, REPEATS times,
# then the paper preset's full lift once with each (2 threads). Writes bench/results/compare-NAME.csv
# (ns per sphere-step, lift wall time and the lift's angle, which must be the same bits for both; each row
# names its build by the binary's file name, the CPU and the commit the repository was at).
# Use it before and after a change that should not cost speed (a refactor, a new build target), on a
# quiet machine: nothing else on the cores.
#
# usage: bench/compare-builds.sh BIN_A BIN_B [REPEATS] [NAME]     (BIN_A for example a copy of the old
#        target/release/repose; NAME defaults to "builds")
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
a="${1:?usage: compare-builds.sh BIN_A BIN_B [REPEATS]}"
b="${2:?usage: compare-builds.sh BIN_A BIN_B [REPEATS]}"
reps="${3:-3}"
name="${4:-builds}"
mkdir -p "$here/bench/results"
csv="$here/bench/results/compare-$name.csv"
tmp="$csv.tmp"
echo "what,repeat,threads,build,value,unit,angle_deg,cpu,commit" >"$tmp"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
tail_cols="\"$cpu\",$commit"
ns() { "$1" bench --threads "$2" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ns_per_sphere_step"])'; }
for r in $(seq 1 "$reps"); do
  for t in 1 2; do
    for bin in "$a" "$b"; do
      echo "bench,$r,$t,$(basename "$bin"),$(ns "$bin" "$t"),ns_per_sphere_step,,$tail_cols" >>"$tmp"
    done
  done
done
lift_row() {
  python3 -c 'import json, sys
d = json.load(sys.stdin)
print("paper_lift,1,2,%s,%s,s,%r,%s" % (sys.argv[1], d["wall_time_s"], d["angle_deg"], sys.argv[2]))' "$(basename "$1")" "$tail_cols"
}
for bin in "$a" "$b"; do
  "$bin" run --preset "$here/presets/paper-anthracite.toml" --threads 2 --json 2>/dev/null | lift_row "$bin" >>"$tmp"
done
mv "$tmp" "$csv"
column -s, -t "$csv"
