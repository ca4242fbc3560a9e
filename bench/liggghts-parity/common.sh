# Shared by heaps.sh and split.sh (sourced): the binary, the physics both codes run, the results file, and
# how a LIGGGHTS deck is run and measured. Needs $preset and $here set; LIGGGHTS decks go under $work.
bin="${REPOSE_BIN:-$here/target/release/repose}"
work="${WORK:-/tmp/repose-parity}"
physics=(--set contact.variant=liggghts --set contact.lever_arm=auto ${SETS:-})
size_max=$(python3 -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["particles"]["size_max_m"])' "$preset")

# open_results DIR: sets $csv to DIR/runs.csv, with its header when new.
open_results() {
  mkdir -p "$1"
  csv="$1/runs.csv"
  [ -f "$csv" ] || echo "code,seed,angle_deg,paper_views_deg,lift_start_s,end_s" >"$csv"
}

# have CODE SEED: true when the results already hold that row.
have() { grep -q "^$1,$2," "$csv"; }

# record CODE SEED ROW: appends a row and says so.
record() { echo "$1,$2,$3" >>"$csv"; echo "${name:-} $1 seed $2: $3"; }

# repose_row SEED [ARGS...]: one Repose lift of the preset, as a row.
repose_row() {
  local seed="$1"; shift
  "$bin" run --preset "$preset" "${physics[@]}" --seed "$seed" --threads 1 "$@" --json \
    | python3 "$here/bench/liggghts-parity/row.py"
}

# liggghts_row DECK SEED [EXPORT ARGS...]: exports the deck (unless it has run already), runs it, and
# measures its final heap, as a row. $DECK_ARGS adds export flags to every deck (for example
# "--cylinder-rows 1" to measure the mesh's edges).
liggghts_row() {
  local deck="$1" seed="$2"; shift 2
  if [ ! -f "$deck/post/final.dump" ]; then
    "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" ${DECK_ARGS:-} "$@" --out "$deck" >/dev/null
    (cd "$deck" && stdbuf -o0 liggghts -in in.lift -log log.lammps >screen.txt 2>&1)
  fi
  local lift end
  lift=$(awk '/^variable tl equal [0-9]/ {print $NF}' "$deck/log.lammps" | tail -1)
  end=$(sed -n 's/.*FINAL .*time=\([0-9.e+-]*\).*/\1/p' "$deck/screen.txt" | tail -1)
  "$bin" measure "$deck/post/final.dump" --size-max-m "$size_max" --json \
    | python3 "$here/bench/liggghts-parity/row.py" "$lift" "$end"
}

# liggghts_column SEED: prints the path of LIGGGHTS' filled column for SEED (needs $name): the
# `post/filled.dump` of the deck heaps.sh ran for NAME and that seed when there is one; otherwise a deck
# run only until it writes that column (its log shows the lift's start time), then stopped: the fill
# costs a few minutes where the paper preset's lift costs a quarter of an hour.
liggghts_column() {
  local seed="$1" full="$work/$name-liggghts/seed-$1" deck="$work/$name-liggghts-fill/seed-$1"
  if [ -f "$full/post/filled.dump" ]; then echo "$full/post/filled.dump"; return; fi
  if ! grep -qs '^variable tl equal [0-9]' "$deck/log.lammps"; then
    rm -rf "$deck"
    "$bin" export liggghts --preset "$preset" "${physics[@]}" --seed "$seed" --out "$deck" >/dev/null
    (cd "$deck" && exec liggghts -in in.lift -log log.lammps >screen.txt 2>&1) &
    local pid=$!
    until grep -qs '^variable tl equal [0-9]' "$deck/log.lammps"; do
      kill -0 "$pid" 2>/dev/null || { echo "LIGGGHTS stopped before its column (seed $seed)" >&2; exit 1; }
      sleep 2
    done
    kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  echo "$deck/post/filled.dump"
}
