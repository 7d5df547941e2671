#!/usr/bin/python3
"""Scores rtw-defects and rtw-roughness against rtw-synth's truth (the study, data/Makefile).

defects: DIR/NN.csv (rtw-defects of one journey) and DIR/fused.csv (all journeys fused) against
truth/defects.csv. A detection hits a true defect of the same rail when its position is within
--distance metres of the true centre (for a corrugation patch: of the patch, half its length
either side). Matching is one to one, nearest first. Precision = hits / detections, recall =
hits / true defects; per true kind (recall), per detected kind (precision), per speed class
(per-journey lists), and the depth error of the hits (detected - true, mm).

roughness: DIR/NN.est.csv and DIR/NN.truth.csv (rtw-roughness of the estimate and of the true
profile over the same sections): per band, the mean and RMS over journeys of the difference of
the `all` levels (estimate - truth, dB).
"""
import argparse
import csv
import math
import os
import statistics

KINDS = ["weld", "dipped_joint", "squat", "corrugation"]


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(row for row in f if not row.startswith("#")))


def match(truth, found, distance):
    """Pairs (truth index, found index), one to one, nearest first."""
    pairs = []
    for i, t in enumerate(truth):
        for j, d in enumerate(found):
            if t["rail"] != d["rail"]:
                continue
            gap = abs(float(t["position"]) - float(d["position"]))
            reach = distance + (0.5 * float(t["length"]) if t["kind"] == "corrugation" else 0)
            if gap <= reach:
                pairs.append((gap, i, j))
    pairs.sort()
    used_t, used_d, out = set(), set(), []
    for _, i, j in pairs:
        if i not in used_t and j not in used_d:
            used_t.add(i), used_d.add(j), out.append((i, j))
    return out


def covered(truth, lo, hi):
    return [t for t in truth if lo <= float(t["position"]) <= hi]


def ratio(a, b):
    return a / b if b else float("nan")


def score(truth, found, distance):
    hits = match(truth, found, distance)
    s = {"true": len(truth), "found": len(found), "hits": len(hits)}
    for k in KINDS:
        s[f"true_{k}"] = sum(t["kind"] == k for t in truth)
        s[f"found_{k}"] = sum(d["kind"] == k for d in found)
        s[f"recalled_{k}"] = sum(truth[i]["kind"] == k for i, _ in hits)
        s[f"correct_{k}"] = sum(found[j]["kind"] == k for _, j in hits)  # hits among those called k
        s[f"kind_ok_{k}"] = sum(truth[i]["kind"] == k and found[j]["kind"] == k for i, j in hits)
        s[f"depth_err_{k}"] = [1e3 * (float(found[j]["depth"]) - float(truth[i]["depth"]))
                               for i, j in hits if truth[i]["kind"] == k]
    return s


def add(a, b):
    for k, v in b.items():
        a[k] = a.get(k, [] if isinstance(v, list) else 0) + v
    return a


def fmt(v, d=2):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{d}f}"


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def defect_rows(label, s):
    row = [label, str(s["true"]), str(s["found"]), fmt(ratio(s["hits"], s["found"])),
           fmt(ratio(s["hits"], s["true"]))]
    for k in KINDS:
        row.append(fmt(ratio(s[f"recalled_{k}"], s[f"true_{k}"])))
    for k in KINDS:
        row.append(fmt(ratio(s[f"correct_{k}"], s[f"found_{k}"])))
    for k in KINDS:
        e = s[f"depth_err_{k}"]
        row.append(fmt(statistics.median([abs(x) for x in e]) if e else float("nan"), 3))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--truth", required=True, help="truth/defects.csv")
    ap.add_argument("--defects", required=True, help="folder of NN.csv and fused.csv")
    ap.add_argument("--roughness", help="folder of NN.est.csv and NN.truth.csv")
    ap.add_argument("--split", default="test")
    ap.add_argument("--distance", type=float, default=0.3)
    ap.add_argument("--span", nargs=2, type=float, default=[0, 100],
                    help="track span scored (m): the segment every journey covers")
    ap.add_argument("--csv", required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    journeys = [r for r in read_csv(a.manifest) if r["split"] == a.split]
    truth = covered(read_csv(a.truth), *a.span)
    classes = sorted({r["speed_class"] for r in journeys}, key=lambda c: -float(c))
    head = ["journeys", "true", "found", "precision", "recall"] + \
        [f"recall {k}" for k in KINDS] + [f"precision {k}" for k in KINDS] + \
        [f"depth err {k} (mm)" for k in KINDS]
    table = []
    per_class = {}
    for j in journeys:
        found = covered(read_csv(os.path.join(a.defects, f"{j['journey']}.csv")), *a.span)
        add(per_class.setdefault(j["speed_class"], {}), score(truth, found, a.distance))
    total = {}
    for c in classes:
        table.append(defect_rows(f"each alone, {c} km/h", per_class[c]))
        add(total, per_class[c])
    table.append(defect_rows("each alone, all", total))
    fused = covered(read_csv(os.path.join(a.defects, "fused.csv")), *a.span)
    table.append(defect_rows(f"fused ({len(journeys)} journeys)", score(truth, fused, a.distance)))
    two = [d for d in fused if int(d["journeys"]) >= 2]
    table.append(defect_rows("fused, seen at least twice", score(truth, two, a.distance)))
    lines = [f"Defects: {a.split} journeys {', '.join(j['journey'] for j in journeys)}, both rails, "
             f"track {a.span[0]:g}-{a.span[1]:g} m; a hit is within {a.distance:g} m of the true "
             "centre (a corrugation patch: of the patch). Depth error: median |detected - true|.",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in table]
    with open(a.csv, "w") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerows(table)
    if a.roughness:
        diffs = {}
        for j in journeys:
            est = read_csv(os.path.join(a.roughness, f"{j['journey']}.est.csv"))
            tru = read_csv(os.path.join(a.roughness, f"{j['journey']}.truth.csv"))
            for e, t in zip(est, tru):
                x, y = float(e["all"]), float(t["all"])
                if not (math.isnan(x) or math.isnan(y)):
                    diffs.setdefault(e["wavelength"], []).append((x - y, y, float(t["limit"])))
        lines += ["", "Roughness: third-octave levels (dB re 1 um) of the estimated profile against "
                  "those of the true profile over the same sections, mean over the journeys.", "",
                  "| wavelength (mm) | ISO 3095 limit | truth | estimate - truth: mean | RMS |",
                  "|---|---|---|---|---|"]
        for wl, v in diffs.items():
            d = [x for x, _, _ in v]
            lines.append(f"| {1e3 * float(wl):g} | {v[0][2]:.1f} | "
                         f"{statistics.mean(y for _, y, _ in v):.1f} | {statistics.mean(d):+.1f} | {rms(d):.1f} |")
    with open(a.output, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
