#!/usr/bin/python3
"""Scores roughness spectra against the true profile's, per speed class (the study).

Usage: roughness_score.py --manifest M.csv --truth ROUGH_TRUTH.csv --method NAME=DIR...
                          --journeys J... --csv OUT.csv -o OUT.md

DIR/NN.csv is rtw-roughness of journey NN (20 m sections on the track); the truth's is
rtw-roughness of the true profile over the same sections. Per method, speed class and
third-octave band, over the journeys' sections where both have a level: the mean and the SD of
the difference (dB). A method from the ABA (rtw-roughness --from-aba: columns s<START>_lo and
_hi) also has the share of band-sections whose interval holds the truth's level (an upper bound
holds it when the truth is at or below it) and the share it carries as a number, not a bound.
"""
import csv
import math
import os

import scoring


def read(path):
    """{wavelength: {start: (level, lo, hi)}} of one rtw-roughness CSV."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for r in rows:
        sec = {}
        for key in r:
            if key.startswith("s") and not key.endswith(("_lo", "_hi")):
                lo, hi = r.get(key + "_lo"), r.get(key + "_hi")
                sec[key[1:]] = (float(r[key]), float(lo) if lo else None, float(hi) if hi else None)
        out[r["wavelength"]] = sec
    return out


def fmt(v, digits=1):
    return "-" if v is None or math.isnan(v) else f"{v:.{digits}f}"


def mm(wavelength):
    """A band's wavelength (m) in mm as it is named: 40, 31.5, 6.3."""
    return f"{round(float(wavelength) * 1000, 1):g}"


def main():
    args, speed, classes = scoring.study_arguments(__doc__)
    truth = read(args.truth)
    bands = list(truth.keys())
    rows = []
    for spec in args.method:
        name, _, folder = spec.partition("=")
        est = {j: read(os.path.join(folder, f"{j}.csv")) for j in args.journeys}
        for cls in classes:
            for band in bands:
                diffs, covered, cells, numbers = [], 0, 0, 0
                for j in args.journeys:
                    if speed[j] != cls:
                        continue
                    for start, (level, lo, hi) in est[j].get(band, {}).items():
                        t = truth[band].get(start, (math.nan,))[0]
                        if math.isnan(t) or (math.isnan(level) and (hi is None or math.isnan(hi))):
                            continue
                        cells += 1
                        if not math.isnan(level):
                            numbers += 1
                            diffs.append(level - t)
                        if hi is not None:
                            covered += (t <= hi) and (math.isnan(level) or t >= lo)
                n = len(diffs)
                mean = sum(diffs) / n if n else math.nan
                sd = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1)) if n > 1 else math.nan
                interval = any(lo is not None for j in est for s in est[j].get(band, {}).values()
                               for lo in [s[1]])
                rows.append({"speed_class": cls, "wavelength": band, "method": name,
                             "sections": n, "mean_db": mean, "sd_db": sd,
                             "coverage": covered / cells if interval and cells else math.nan,
                             "carried": numbers / cells if cells else math.nan})
    with open(args.csv, "w") as f:
        w = csv.writer(f)
        keys = ["speed_class", "wavelength", "method", "sections", "mean_db", "sd_db", "coverage",
                "carried"]
        w.writerow(keys)
        for r in rows:
            w.writerow([r[k] if isinstance(r[k], (str, int)) else f"{r[k]:.3f}" for k in keys])
    methods = [m.partition("=")[0] for m in args.method]
    by = {(r["speed_class"], r["wavelength"], r["method"]): r for r in rows}
    lines = ["Left rail roughness per 20 m section against the true profile's, by speed class: "
             "mean difference in dB (SD); for the ABA route also the 90 % interval's coverage and "
             "the share of band-sections carried as a number (the rest are upper bounds).", ""]
    for cls in classes:
        head = ["wavelength (mm)"] + [f"{m}: mean (SD)" for m in methods]
        spectral = [m for m in methods if any(not math.isnan(by[(cls, b, m)]["coverage"])
                                              for b in bands)]
        head += [f"{m}: coverage" for m in spectral] + [f"{m}: carried" for m in spectral]
        lines += [f"{cls} km/h:", "", "| " + " | ".join(head) + " |",
                  "|" + "---|" * len(head)]
        for b in bands:
            cells = [f"{float(b) * 1000:g}"]
            for m in methods:
                r = by[(cls, b, m)]
                cells.append(f"{fmt(r['mean_db'])} ({fmt(r['sd_db'])})")
            cells += [fmt(by[(cls, b, m)]["coverage"], 2) for m in spectral]
            cells += [fmt(by[(cls, b, m)]["carried"], 2) for m in spectral]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        for m in spectral:
            carried = [b for b in bands if by[(cls, b, m)]["carried"] >= 0.5]
            within, reached = None, True
            for b in bands:  # long to short: the last band of an unbroken run within 2 dB
                r = by[(cls, b, m)]
                if reached and not math.isnan(r["mean_db"]) and abs(r["mean_db"]) <= 2:
                    within = b
                else:
                    reached = False
            lines.append(f"{m} at {cls} km/h: the shortest band carried as a number in at least "
                         f"half the sections {mm(carried[-1]) if carried else '-'}"
                         f" mm; every band from 400 mm down to "
                         f"{mm(within) if within else '-'} mm within 2 dB of the "
                         "truth.")
            lines.append("")
    with open(args.o, "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
