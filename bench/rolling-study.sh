#!/usr/bin/env bash
# The rolling-friction study (docs/calibration.md): for each candidate design in presets/rolling-study/,
# the paper preset's lift at A = 0.01 and 0.05 with common-seed replicates, two lifts at a time.
# Finished runs are kept in results/rolling-study/<candidate>/runs.csv; run it again to resume.
#
#   bench/rolling-study.sh [CANDIDATE ...]     (default: element contact-com round limiter)
#   REPOSE_BIN=path/to/repose bench/rolling-study.sh   (default: target/release/repose, built if missing)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${REPOSE_BIN:-$here/target/release/repose}"
[ -x "$bin" ] || (cd "$here" && cargo build --release)
candidates=("$@")
[ ${#candidates[@]} -gt 0 ] || candidates=(element contact-com round limiter)
for c in "${candidates[@]}"; do
  out="$here/results/rolling-study/$c"
  mkdir -p "$out"
  resume=()
  [ -f "$out/runs.csv" ] && resume=(--resume)
  echo "== $c"
  "$bin" doe --design "$here/presets/rolling-study/$c.toml" --out "$out" --jobs "${JOBS:-2}" --threads "${THREADS:-2}" "${resume[@]}" \
    >"$out/analysis.txt" 2>"$out/log.txt"
done

# The slopes, blocked by replicate (common fills), of every candidate with runs, from `analyze --json`.
summary="$here/results/rolling-study/summary.txt"
slope='import json, sys
d = json.load(sys.stdin)
a = next(t for t in d["regression"]["terms"] if t["name"] == "A")
for p in d["points"]:
    print("  A = %g: %d lifts, %.2f +- %.2f deg (SE %.2f)" % (p["values"][0], p["n"], p["mean"], p["sd"], p["se"]))
pe = d.get("lack_of_fit") or {}
if "sd_pure_error" in pe:
    print("  pure error SD %.2f deg (%d df)" % (pe["sd_pure_error"], pe["df_pure_error"]))
print("  %s: d(theta)/dA = %.1f +- %.1f deg per unit, p = %.3g" % (sys.argv[1], a["coef"], a["std_err"], a["p"]))'
{
  echo "# d(theta)/dA per candidate: repose analyze --factors A, and with --block-replicates"
  for d in "$here"/results/rolling-study/*/; do
    [ -f "$d/runs.csv" ] || continue
    echo "== $(basename "$d")"
    "$bin" analyze --runs "$d/runs.csv" --target 31.47 --factors A --json | python3 -c "$slope" unblocked \
      || echo "  (no slope yet: $(basename "$d") has one level of A)"
    "$bin" analyze --runs "$d/runs.csv" --target 31.47 --factors A --block-replicates --json 2>/dev/null \
      | python3 -c "$slope" "blocked by replicate" | tail -1 || true
  done
} >"$summary.tmp" && mv "$summary.tmp" "$summary"
