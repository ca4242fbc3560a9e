#!/usr/bin/env bash
# The paper's campaign redone (docs/calibration.md): presets/paper-table2.toml, nine points x three
# common-seed replicates at the full paper settings, two lifts at a time, into results/paper-campaign/;
# then the analysis with the inverse solve for A at B = 0.03 against the real test (31.47 +- 1.6 deg, three
# tests), and the validation: five replicates at the calibrated A against the real test's angles.
# Every finished lift is kept in runs.csv: run it again to resume.
#
#   bench/paper-campaign.sh            (REPOSE_BIN=path to use another binary)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${REPOSE_BIN:-$here/target/release/repose}"
[ -x "$bin" ] || (cd "$here" && cargo build --release)
out="$here/results/paper-campaign"
mkdir -p "$out"
resume=()
[ -f "$out/runs.csv" ] && resume=(--resume)
start=$(date +%s)
"$bin" doe --design "$here/presets/paper-table2.toml" --out "$out" --jobs "${JOBS:-2}" --threads "${THREADS:-2}" "${resume[@]}" \
  --solve A --fix B=0.03 --target-sd 1.6 --target-n 3 >"$out/analysis.txt" 2>>"$out/log.txt"
echo "campaign: $(( $(date +%s) - start )) s wall this session" >>"$out/log.txt"
"$bin" analyze --runs "$out/runs.csv" --target 31.47 --solve A --fix B=0.03 --target-sd 1.6 --target-n 3 \
  --block-replicates >"$out/analysis-blocked.txt"
a=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["solution"]["A"])' "$out/analysis.json") ||
  { echo "no calibrated A in $out/analysis.json" >&2; exit 1; }
echo "validation at A = $a" >"$out/validation.txt"
"$bin" validate --preset "$here/presets/paper-anthracite.toml" --set "interactions.coal_coal.rolling_friction=$a" \
  --replicates 5 --jobs 2 --measured 31.72,33.26,29.37 --half-width-deg 0.6 >>"$out/validation.txt" 2>>"$out/log.txt"
