#!/usr/bin/env bash
# The app's lift against the headless one, on the paper preset: `repose gui --time-lift` (the Run view's
# lift on its one simulation thread, redrawn on its events as a user sees it) beside
# `repose run --threads 1`, then the Run view's frame rate while the lift simulates and the view redraws
# every frame (`--fps-seconds --fps-orbit`). Every number comes from the commands' `--json`. Needs a
# display or xvfb-run (apt-get install -y xvfb xauth libgl1-mesa-dri). Run it on a quiet machine; writes
# bench/results/app-vs-cli.csv (each row with the CPU and the commit).
#
# usage: bench/app-vs-cli.sh [BIN]     (default target/release/repose)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/target/release/repose}"
out="$here/bench/results/app-vs-cli.csv"
tmp="$out.tmp"
display() { if [ -n "${DISPLAY:-}" ]; then "$@"; else xvfb-run -a -s "-screen 0 1280x800x24" "$@"; fi; }
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
app=$(display "$bin" gui --time-lift --json 2>/dev/null)
cli=$("$bin" run --preset "$here/presets/paper-anthracite.toml" --threads 1 --json 2>/dev/null)
fps=$(display "$bin" gui --fps-seconds 60 --fps-orbit --json 2>/dev/null)
python3 - "$app" "$cli" "$fps" "$cpu" "$commit" >"$tmp" <<'PY'
import csv, json, sys
app, cli, fps = (json.loads(a) for a in sys.argv[1:4])
cpu, commit = sys.argv[4:6]
if not app["ok"]:
    sys.exit("the app's lift failed: %s" % app["error"])
w = csv.writer(sys.stdout)
w.writerow(["what", "wall_time_s", "steps", "angle_deg", "frames", "mean_fps", "slowest_frame_ms", "cpu", "commit"])
w.writerow(["app_lift", app["lift_wall_time_s"], app["steps"], repr(app["angle_deg"]), app["frames_drawn"], "%.1f" % app["mean_fps"], "", cpu, commit])
w.writerow(["cli_lift_1_thread", cli["wall_time_s"], cli["steps"], repr(cli["angle_deg"]), "", "", "", cpu, commit])
w.writerow(["app_redrawn_every_frame_60s", "", "", "", fps["frames"], "%.1f" % fps["mean_fps"], "%.0f" % fps["slowest_frame_ms"], cpu, commit])
PY
mv "$tmp" "$out"
column -s, -t "$out"
