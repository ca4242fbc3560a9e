#!/usr/bin/env bash
# The time-step study: a preset's lift at several fractions of the Rayleigh step on the same seeds, so
# that each fraction's heaps can be compared seed by seed with the preset's own fraction.
# Each lift's `repose run --json` document is kept in results/timestep-study/NAME/runs/; a lift whose
# document exists is not run again (run the script again to resume, or with more seeds to extend). A lift
# counts only once its document is renamed into place: a killed one leaves at most a .tmp that the next
# run overwrites, and a failed one keeps its error in f<F>-s<S>.json.log and is tried again. The table and
# the paired comparison: timestep-study.py NAME.
#
#   bench/timestep-study.sh PRESET NAME "FRACTIONS" "SEEDS"
#   e.g. bench/timestep-study.sh presets/paper-anthracite.toml paper "0.2 0.3 0.4" "$(seq 1 8)"
#   JOBS=2 (lifts at a time, one thread each), REPOSE_BIN=path (default target/release/repose)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
preset="${1:?usage: timestep-study.sh PRESET NAME FRACTIONS SEEDS}"
name="${2:?usage: timestep-study.sh PRESET NAME FRACTIONS SEEDS}"
fractions="${3:?usage: timestep-study.sh PRESET NAME FRACTIONS SEEDS}"
seeds="${4:?usage: timestep-study.sh PRESET NAME FRACTIONS SEEDS}"
bin="${REPOSE_BIN:-$here/target/release/repose}"
[ -x "$bin" ] || (cd "$here" && cargo build --release)
out="$here/results/timestep-study/$name/runs"
mkdir -p "$out"
preset="$(cd "$(dirname "$preset")" && pwd)/$(basename "$preset")"
echo "$preset" | sed "s|^$here/||" >"$out/../preset.txt"

one() { # FRACTION SEED: one lift into its document, written under a temporary name then renamed
  local f="$1" s="$2" doc="$out/f$1-s$2.json"
  [ -s "$doc" ] && return 0
  if "$bin" run --preset "$preset" --seed "$s" --threads 1 --json \
    --set "numerics.dt_fraction_of_rayleigh=$f" >"$doc.tmp" 2>"$doc.log"; then
    mv "$doc.tmp" "$doc" && rm -f "$doc.log"
  else
    rm -f "$doc.tmp"
    echo "fraction $f seed $s failed: $(tail -1 "$doc.log")" >&2
  fi
}
export -f one
export bin preset out
for s in $seeds; do for f in $fractions; do echo "$f $s"; done; done |
  xargs -P "${JOBS:-2}" -n 2 bash -c 'one "$0" "$1"'
python3 "$here/bench/timestep-study.py" "$name"
