#!/usr/bin/env python3
"""One runs.csv row (angle_deg, paper_views_deg, lift_start_s, end_s) from a JSON document on stdin:
`repose run --json` (phases give the lift's start), or `repose measure --json` with the lift's start and
the end time as arguments (LIGGGHTS' log gives them)."""
import json, sys

d = json.load(sys.stdin)
if "phases" in d:
    lift = next(p["start_s"] for p in d["phases"] if p["phase"] == "lift")
    end = d["sim_time_s"]
else:
    lift, end = (float(a) if a else float("nan") for a in sys.argv[1:3])
print(f"{d['angle_deg']:.4f},{d['paper_views_angle_deg']:.4f},{lift:.3f},{end:.3f}")
