#!/usr/bin/env bash
# `repose calibrate` on the paper preset, beside the committed factorial (results/paper-campaign/): the
# coal-coal rolling friction A over 0.005-0.1 at B = 0.03 (the preset's) against the real test, 31.47 deg,
#   scattered: SD 1.6 deg over three tests, tolerance 0.005, budget 27 lifts, then 5 validation heaps;
#   exact:     the same target taken as exactly known (SD 0), budget 40 lifts (its projection gives the lifts the tolerance takes).
# Two lifts at a time, one thread each, into results/calibrate-paper/<case>/; run it again to resume.
# The wall time of each call is appended to results/calibrate-paper/wall.txt.
#
#   bench/calibrate-paper.sh [scattered|exact ...]     (REPOSE_BIN=path to use another binary)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${REPOSE_BIN:-$here/target/release/repose}"
[ -x "$bin" ] || (cd "$here" && cargo build --release)
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(scattered exact)
root="$here/results/calibrate-paper"
mkdir -p "$root"
for c in "${cases[@]}"; do
  case "$c" in
    scattered) extra=(--target-sd 1.6 --target-n 3 --max-lifts 27 --validate 5) ;;
    exact) extra=(--target-sd 0 --target-n 1 --max-lifts 40) ;;
    *) echo "unknown case $c (scattered, exact)" >&2; exit 2 ;;
  esac
  out="$root/$c"
  resume=()
  [ -f "$out/runs.csv" ] && resume=(--resume)
  start=$(date +%s)
  "$bin" calibrate --preset "$here/presets/paper-anthracite.toml" \
    --factor interactions.coal_coal.rolling_friction=0.005:0.1 --name A --target 31.47 \
    --tolerance 0.005 "${extra[@]}" --jobs 2 --threads 2 --out "$out" "${resume[@]}" \
    >"$out.summary.txt" 2>>"$root/$c.log"
  echo "$c: $(( $(date +%s) - start )) s wall for this call ($(nproc) cores)" >>"$root/wall.txt"
done
