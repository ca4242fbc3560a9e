#!/usr/bin/env bash
# A preset exported as a LIGGGHTS deck (`repose export liggghts`), run with LIGGGHTS-PUBLIC (Debian's
# liggghts, installed if missing) for N seeds, each heap measured by `repose measure`; then the same
# preset's N replicates in Repose, side by side (`repose validate` with the LIGGGHTS angles as "measured").
#
#   bench/liggghts-export.sh [PRESET] [N]     (default: presets/demo-fast.toml, 3)
# Output also in results/liggghts-export.txt. The two codes' rolling torques differ by design (see
# src/experiment/interop/export_liggghts.rs), so their angles need not agree.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
preset="${1:-$here/presets/demo-fast.toml}"
n="${2:-3}"
bin="${REPOSE_BIN:-$here/target/release/repose}"
[ -x "$bin" ] || (cd "$here" && cargo build --release)
mkdir -p "$here/results"
exec > >(tee "$here/results/liggghts-export.txt") 2>&1
if ! command -v liggghts >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends liggghts >/dev/null
fi
work="${WORK:-$(mktemp -d /tmp/repose-liggghts.XXXXXX)}"
echo "preset $preset, $n seeds, working in $work"
angles=()
for seed in $(seq "$n"); do
  deck="$work/seed-$seed"
  "$bin" export liggghts --preset "$preset" --seed "$seed" --out "$deck" >/dev/null
  start=$(date +%s)
  (cd "$deck" && stdbuf -o0 liggghts -in in.lift -log log.lammps >screen.txt 2>&1) || {
    echo "LIGGGHTS failed for seed $seed:"; tail -5 "$deck/screen.txt"; exit 1; }
  wall=$(( $(date +%s) - start ))
  size_max=$(python3 -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["particles"]["size_max_m"])' "$preset")
  line=$("$bin" measure "$deck/post/final.dump" ${size_max:+--size-max-m "$size_max"})
  angle=$("$bin" measure "$deck/post/final.dump" ${size_max:+--size-max-m "$size_max"} --json \
    | python3 -c 'import json, sys; print(json.load(sys.stdin)["angle_deg"])')
  echo "LIGGGHTS seed $seed (${wall} s): $line"
  angles+=("$angle")
done
echo "--- Repose, $n replicates of the same preset; 'measured' = the LIGGGHTS heaps above"
"$bin" validate --preset "$preset" --replicates "$n" --jobs 2 --measured "$(IFS=,; echo "${angles[*]}")"
