#!/usr/bin/env bash
# The wall time of a whole campaign: DESIGN's runs into a fresh folder with JOBS lifts at a time on
# THREADS threads in all, then its angles set beside a reference runs.csv (same design and physics:
# they must be the same bits). Appends a row to bench/results/campaign-time.csv (with the CPU and the
# commit). Run it on a quiet machine: nothing else on the cores.
#
# usage: bench/time-campaign.sh [DESIGN] [JOBS] [THREADS] [REFERENCE_RUNS_CSV]
#        (defaults: presets/paper-table2.toml, 2, 2, results/paper-campaign/runs.csv;
#         REPOSE_BIN=path to use another binary)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${REPOSE_BIN:-$here/target/release/repose}"
design="${1:-$here/presets/paper-table2.toml}"
jobs="${2:-2}"
threads="${3:-2}"
reference="${4:-$here/results/paper-campaign/runs.csv}"
out="$(mktemp -d "${TMPDIR:-/tmp}/repose-campaign-time.XXXXXX")"
csv="$here/bench/results/campaign-time.csv"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
start=$(date +%s.%N)
"$bin" doe --design "$design" --out "$out" --jobs "$jobs" --threads "$threads" --json >"$out/doe.json" 2>"$out/log.txt"
end=$(date +%s.%N)
[ -f "$csv" ] || echo "design,lifts,jobs,threads,wall_s,same_angles_as_reference,cpu,commit" >"$csv"
python3 - "$out/runs.csv" "$reference" "$start" "$end" "$(basename "$design")" "$jobs" "$threads" "$cpu" "$commit" >>"$csv" <<'PY'
import csv, sys
runs, reference, start, end, design, jobs, threads, cpu, commit = sys.argv[1:]
def angles(path):
    with open(path) as f:
        return {(r["run"], r["replicate"]): r["angle_deg"] for r in csv.DictReader(f)}
new = angles(runs)
try:
    ref = angles(reference)
    same = "yes" if new == ref else "no (%d of %d differ)" % (sum(new.get(k) != v for k, v in ref.items()), len(ref))
except FileNotFoundError:
    same = "no reference"
w = csv.writer(sys.stdout)
w.writerow([design, len(new), jobs, threads, "%.0f" % (float(end) - float(start)), same, cpu, commit])
PY
tail -1 "$csv"
echo "runs in $out"
