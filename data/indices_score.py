#!/usr/bin/python3
"""Scores rtw-indices of each method's profile against those of the true profile (the study).

Usage: indices_score.py --manifest M.csv --truth DIR --method NAME=DIR... --journeys J...
                        --csv OUT.csv -o OUT.md

DIR/NN.csv is rtw-indices of journey NN (20 m sections); the truth's are of the true profile at
the same frames, put on the track by the same recorded positions, so that a section holds the
same samples in both and an index's error is the estimate's alone. Per method, speed class
(and all) and index: the number of sections where both carry it, the truth's mean (mm), the
RMS error (mm) and the mean relative error |est - truth| / truth (%). The CSV has every index;
the table the ones the issue's targets name (RMS and peak in the bands carried at every speed,
the 1 m and 3 m versines, the reprofiling bands' peak-to-valley, the isolated peak).
"""
import csv
import math
import os

import scoring


def index_columns(header):
    """The CSV's index columns (in mm), after the section and band columns."""
    return [c for c in header if c.endswith("_mm")]


TABLE = ["rms_0.3-1m_mm", "peak_0.3-1m_mm", "rms_1-3m_mm", "peak_1-3m_mm", "versine_1m_mm",
         "versine_3m_mm", "ptv_30-100mm_mm", "ptv_100-300mm_mm", "ptv_300-1000mm_mm",
         "isolated_peak_mm"]


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {r["start_m"]: r for r in rows}, (list(rows[0].keys()) if rows else [])


def main():
    args, speed, classes = scoring.study_arguments(__doc__)
    out = []
    for spec in args.method:
        name, _, folder = spec.partition("=")
        pairs = {}  # (class, index) -> [(est, truth)]
        for j in args.journeys:
            truth, header = read(os.path.join(args.truth, f"{j}.csv"))
            est, _ = read(os.path.join(folder, f"{j}.csv"))
            for start, t in truth.items():
                e = est.get(start)
                if e is None:
                    continue
                for col in index_columns(header):
                    if t[col] != "" and e.get(col, "") != "":
                        for c in (speed[j], "all"):
                            pairs.setdefault((c, col), []).append((float(e[col]), float(t[col])))
        for (c, col), p in sorted(pairs.items()):
            n = len(p)
            rmse = math.sqrt(sum((e - t) ** 2 for e, t in p) / n)
            rel = 100 * sum(abs(e - t) / t for e, t in p if t > 0) / max(1, sum(t > 0 for _, t in p))
            out.append({"method": name, "speed_kmh": c, "index": col, "sections": n,
                        "truth_mean_mm": sum(t for _, t in p) / n, "rmse_mm": rmse,
                        "mean_rel_error_pct": rel})
    with open(args.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        w.writeheader()
        for r in out:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})
    # The table: per method (rows) and index (columns), all speeds: RMS error in mm and the mean
    # relative error in %.
    methods = [s.partition("=")[0] for s in args.method]
    from study_summary import NAMES
    cell = {(r["method"], r["index"]): r for r in out if r["speed_kmh"] == "all"}
    with open(args.o, "w") as f:
        f.write("Section indices (rtw-indices, 20 m sections) of each method's profile against the "
                "true profile's, test journeys, left rail, all speeds: RMS error in mm (mean "
                "relative error in %); the truth's mean in the first row.\n\n")
        f.write("| method | " + " | ".join(c[:-3] for c in TABLE) + " |\n")
        f.write("|---|" + "---|" * len(TABLE) + "\n")
        first = methods[0]
        f.write("| truth (mean, mm) | " + " | ".join(
            f"{cell[(first, c)]['truth_mean_mm']:.3f}" if (first, c) in cell else "-"
            for c in TABLE) + " |\n")
        for m in methods:
            f.write(f"| {NAMES.get(m, m)} | " + " | ".join(
                f"{cell[(m, c)]['rmse_mm']:.3f} ({cell[(m, c)]['mean_rel_error_pct']:.0f} %)"
                if (m, c) in cell else "-" for c in TABLE) + " |\n")


if __name__ == "__main__":
    main()
