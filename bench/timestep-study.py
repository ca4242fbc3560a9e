#!/usr/bin/env python3
"""The time-step study's tables from its lifts' JSON documents (bench/timestep-study.sh).

Writes results/timestep-study/NAME/runs.csv (one row per lift) and summary.md: per fraction of the
Rayleigh step the heaps' angle, steps, wall time, worst overlap and residual energy; and each fraction
against the smallest on the seeds both ran (paired differences). A fraction counts as equivalent when
the mean paired difference is within two of its standard errors and under 0.5 deg (issue 35's rule).

usage: timestep-study.py NAME
"""
import csv
import json
import math
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
COLUMNS = [
    "fraction", "seed", "angle_deg", "paper_views_angle_deg", "heap_height_m", "clumps", "removed",
    "steps", "lift_steps", "dt_s", "sim_time_s", "wall_time_s", "peak_overlap_fraction",
    "final_ke_per_clump_j",
]


def row(path):
    d = json.loads(path.read_text())
    fraction = float(path.name.split("-s")[0][1:])
    starts = {p["phase"]: p["start_step"] for p in d["phases"]}
    return {
        "fraction": fraction,
        "seed": d["seed"],
        "angle_deg": d["angle_deg"],
        "paper_views_angle_deg": d["paper_views_angle_deg"],
        "heap_height_m": statistics.mean(d["heap_height_m"]),
        "clumps": d["clumps"],
        "removed": d["removed"],
        "steps": d["steps"],
        "lift_steps": starts.get("post", d["steps"]) - starts.get("lift", 0),
        "dt_s": d["dt_s"],
        "sim_time_s": d["sim_time_s"],
        "wall_time_s": d["wall_time_s"],
        "peak_overlap_fraction": d.get("peak_overlap_fraction", float("nan")),
        "final_ke_per_clump_j": d["final_ke_per_clump_j"],
    }


def mean_sd(xs):
    m = statistics.mean(xs)
    return m, (statistics.stdev(xs) if len(xs) > 1 else float("nan"))


def main():
    name = sys.argv[1]
    folder = HERE / "results" / "timestep-study" / name
    rows = sorted((row(p) for p in (folder / "runs").glob("f*-s*.json")),
                  key=lambda r: (r["fraction"], r["seed"]))
    with open(folder / "runs.csv.tmp", "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    (folder / "runs.csv.tmp").rename(folder / "runs.csv")

    fractions = sorted({r["fraction"] for r in rows})
    by = {(r["fraction"], r["seed"]): r for r in rows}
    preset = (folder / "preset.txt").read_text().strip() if (folder / "preset.txt").exists() else "?"
    out = [f"# Time-step study: {preset}", "",
           "Lifts on one thread each (`bench/timestep-study.sh`); wall times shared the machine with the "
           "study's other lift, so they compare fractions, not builds.", "",
           "| fraction | lifts | angle (deg) mean ± SD | heap height (mm) | steps | wall (s) | worst overlap "
           "(% of R) max / mean | final KE per clump (J) |",
           "|---|---|---|---|---|---|---|---|"]
    for fr in fractions:
        rs = [r for r in rows if r["fraction"] == fr]
        a, sd = mean_sd([r["angle_deg"] for r in rs])
        ov = [r["peak_overlap_fraction"] for r in rs]
        out.append(
            f"| {fr:g} | {len(rs)} | {a:.2f} ± {sd:.2f} | "
            f"{1000 * statistics.mean(r['heap_height_m'] for r in rs):.1f} | "
            f"{statistics.mean(r['steps'] for r in rs):,.0f} | "
            f"{statistics.mean(r['wall_time_s'] for r in rs):.1f} | "
            f"{100 * max(ov):.2f} / {100 * statistics.mean(ov):.2f} | "
            f"{statistics.mean(r['final_ke_per_clump_j'] for r in rs):.2e} |")
    ref = fractions[0] if fractions else None
    out += ["", f"Paired with fraction {ref:g} on the seeds both ran (difference = fraction − {ref:g}):", "",
            "| fraction | pairs | mean difference (deg) | SE | within 2 SE and under 0.5 deg | steps ratio |",
            "|---|---|---|---|---|---|"] if ref is not None else []
    for fr in fractions[1:]:
        seeds = sorted(s for (f, s) in by if f == fr and (ref, s) in by)
        if not seeds:
            continue
        d = [by[(fr, s)]["angle_deg"] - by[(ref, s)]["angle_deg"] for s in seeds]
        m, sd = mean_sd(d)
        se = sd / math.sqrt(len(d)) if len(d) > 1 else float("nan")
        ok = abs(m) <= 2 * se and abs(m) < 0.5
        ratio = statistics.mean(by[(fr, s)]["steps"] / by[(ref, s)]["steps"] for s in seeds)
        out.append(f"| {fr:g} | {len(d)} | {m:+.2f} | {se:.2f} | {'yes' if ok else 'no'} | {ratio:.3f} |")
    (folder / "summary.md").write_text("\n".join(out) + "\n")
    print("\n".join(out))


if __name__ == "__main__":
    main()
