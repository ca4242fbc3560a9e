#!/usr/bin/env bash
# The lift's wall time as a user sees it: each preset's whole `repose run` REPEATS times on THREADS
# threads, with its steps, angle and engine phases. Writes bench/results/lift-times.csv (each row with
# the CPU and the commit) and prints each preset's median. Run it on a quiet machine.
#
# usage: bench/lift-times.sh [REPEATS] [THREADS] [PRESET...]
#        (defaults: 3, 2, presets/paper-anthracite.toml presets/demo-fast.toml; REPOSE_BIN=path to use
#         another binary)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${REPOSE_BIN:-$here/target/release/repose}"
reps="${1:-3}"
threads="${2:-2}"
shift $(( $# > 2 ? 2 : $# ))
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=("$here/presets/paper-anthracite.toml" "$here/presets/demo-fast.toml")
csv="$here/bench/results/lift-times.csv"
tmp="$csv.tmp"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
echo "preset,repeat,threads,wall_time_s,steps,angle_deg,integrate_s,walls_s,pairs_s,neighbor_s,accumulate_s,cpu,commit" >"$tmp"
for r in $(seq 1 "$reps"); do
  for p in "${presets[@]}"; do
    "$bin" run --preset "$p" --threads "$threads" --json 2>/dev/null |
      python3 -c 'import json, sys
d = json.load(sys.stdin)
e = d["engine_phases_s"]
print("%s,%s,%s,%.2f,%d,%r,%.2f,%.2f,%.2f,%.2f,%.2f,\"%s\",%s" % (sys.argv[1], sys.argv[2], sys.argv[3],
      d["wall_time_s"], d["steps"], d["angle_deg"], e["integrate"], e["walls"], e["pairs"], e["neighbor"],
      e["accumulate"], sys.argv[4], sys.argv[5]))' "$(basename "$p")" "$r" "$threads" "$cpu" "$commit" >>"$tmp"
  done
done
mv "$tmp" "$csv"
python3 - "$csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for p in dict.fromkeys(r["preset"] for r in rows):
    walls = [float(r["wall_time_s"]) for r in rows if r["preset"] == p]
    print("%s: median %.2f s of %d (%.2f-%.2f s)" % (p, statistics.median(walls), len(walls), min(walls), max(walls)))
PY
