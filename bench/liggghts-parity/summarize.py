#!/usr/bin/env python3
"""The parity table from results/liggghts-parity/*/runs.csv: per folder and code, n, mean ± SD (sample SD)
of the angle, and for each pair of codes in a folder the difference of the means ± its standard error
(Welch), on the seeds both codes ran and on all seeds. Writes results/liggghts-parity/summary.md.

    python3 bench/liggghts-parity/summarize.py
"""
import csv, math, os, statistics as st

HERE = os.path.dirname(os.path.abspath(__file__))
DIR = os.path.join(os.path.dirname(os.path.dirname(HERE)), "results", "liggghts-parity")


def stats(v):
    return len(v), st.mean(v), (st.stdev(v) if len(v) > 1 else float("nan"))


def main():
    lines = ["# Heap-level parity: angle of repose (8 azimuths), mean ± SD over seeds",
             "", "Written by `bench/liggghts-parity/summarize.py` from the `runs.csv` files beside it.", "",
             "| folder | code | n | mean ± SD (°) | seeds |", "|---|---|---|---|---|"]
    diffs = ["", "| folder | A − B | n | difference ± SE (°) | within 1.5° and 2 SE |", "|---|---|---|---|---|"]
    for folder in sorted(os.listdir(DIR)):
        path = os.path.join(DIR, folder, "runs.csv")
        if not os.path.isfile(path):
            continue
        by_code = {}
        for row in csv.DictReader(open(path)):
            by_code.setdefault(row["code"], {})[int(row["seed"])] = float(row["angle_deg"])
        for code, runs in by_code.items():
            n, m, sd = stats(list(runs.values()))
            seeds = sorted(runs)
            lines.append(f"| {folder} | {code} | {n} | {m:.2f} ± {sd:.2f} | {seeds[0]}–{seeds[-1]} |")
        codes = list(by_code)
        for i, a in enumerate(codes):
            for b in codes[i + 1:]:
                va, vb = list(by_code[a].values()), list(by_code[b].values())
                if len(va) < 2 or len(vb) < 2:
                    continue
                d = st.mean(va) - st.mean(vb)
                se = math.sqrt(st.variance(va) / len(va) + st.variance(vb) / len(vb))
                ok = "yes" if abs(d) <= 1.5 and abs(d) <= 2 * se else "no"
                diffs.append(f"| {folder} | {a} − {b} | {len(va)}, {len(vb)} | {d:+.2f} ± {se:.2f} | {ok} |")
                common = sorted(set(by_code[a]) & set(by_code[b]))
                if 2 <= len(common) < max(len(va), len(vb)):
                    pa = [by_code[a][s] for s in common]
                    pb = [by_code[b][s] for s in common]
                    d = st.mean(pa) - st.mean(pb)
                    se = math.sqrt(st.variance(pa) / len(pa) + st.variance(pb) / len(pb))
                    ok = "yes" if abs(d) <= 1.5 and abs(d) <= 2 * se else "no"
                    diffs.append(f"| {folder} (seeds both ran) | {a} − {b} | {len(common)}, {len(common)} | {d:+.2f} ± {se:.2f} | {ok} |")
    open(os.path.join(DIR, "summary.md"), "w").write("\n".join(lines + diffs) + "\n")
    print("\n".join(lines + diffs))


if __name__ == "__main__":
    main()
