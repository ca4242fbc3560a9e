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

# The slopes, blocked by replicate (common fills), of every candidate with runs.
summary="$here/results/rolling-study/summary.txt"
{
  echo "# d(theta)/dA per candidate: repose analyze --factors A --block-replicates (and unblocked)"
  for d in "$here"/results/rolling-study/*/; do
    [ -f "$d/runs.csv" ] || continue
    echo "== $(basename "$d")"
    "$bin" analyze --runs "$d/runs.csv" --target 31.47 --factors A | sed -n '/design points/,/^regression/p;/^  A /p;/pure error/p'
    "$bin" analyze --runs "$d/runs.csv" --target 31.47 --factors A --block-replicates | grep -E '^regression|^  A '
  done
} >"$summary.tmp" && mv "$summary.tmp" "$summary"
