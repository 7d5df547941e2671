#!/usr/bin/python3
"""Scores rtw-defects and rtw-roughness against rtw-synth's truth (the study, data/Makefile).

defects: DIR/NN.csv (rtw-defects of one journey) and DIR/fused.csv (all journeys fused) against
truth/defects.csv, both rails from the ABA, and the left rail from each source given. A detection hits a true defect of the same rail when its position is within
--distance metres of the true centre (for a corrugation patch: of the patch, half its length
either side). Matching is one to one, nearest first. Precision = hits / detections, recall =
hits / true defects; per true kind (recall), per detected kind (precision), per speed class
(per-journey lists), and the depth error of the hits (detected - true, mm).

roughness: DIR/NN.csv (rtw-roughness of an estimate per journey) against the rtw-roughness of
the true profile, section by section (the same sections of the track): per band, the mean and
RMS of the level differences (estimate - truth, dB).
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


def labelled(text):
    label, _, path = text.partition("=")
    if not path:
        raise SystemExit(f"expected LABEL=PATH, not {text}")
    return label, path


def journey_lists(folder, journeys, span, rails):
    out = {}
    for j in journeys:
        rows = covered(read_csv(os.path.join(folder, f"{j['journey']}.csv")), *span)
        out[j["journey"]] = [r for r in rows if r["rail"] in rails]
    return out


def spectrum(path):
    """{section column: {wavelength: level}} of an rtw-roughness CSV."""
    rows = read_csv(path)
    cols = [c for c in rows[0] if c.startswith("s")]
    return {c: {r["wavelength"]: float(r[c]) for r in rows} for c in cols}, \
        {r["wavelength"]: float(r["limit"]) for r in rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--truth", required=True, help="truth/defects.csv")
    ap.add_argument("--aba", required=True, help="folder of NN.csv and fused.csv, both rails")
    ap.add_argument("--left", action="append", default=[], metavar="LABEL=DIR",
                    help="left-rail lists from another source: DIR/NN.csv and DIR/fused.csv")
    ap.add_argument("--left-once", action="append", default=[], metavar="LABEL=FILE",
                    help="one left-rail list (the true profile)")
    ap.add_argument("--rough", action="append", default=[], metavar="LABEL=DIR",
                    help="DIR/NN.csv: rtw-roughness of an estimate of the left rail per journey")
    ap.add_argument("--rough-truth", help="rtw-roughness of the true left profile")
    ap.add_argument("--split", default="test", help="the journeys scored: test, train, val or all")
    ap.add_argument("--distance", type=float, default=0.3)
    ap.add_argument("--span", nargs=2, type=float, default=[0, 100],
                    help="track span scored (m): the segment every journey covers")
    ap.add_argument("--csv", required=True, help="the defect tables as CSV")
    ap.add_argument("--roughness-csv", help="the roughness table as CSV")
    ap.add_argument("--readme", help="a short version of the tables for the README")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    journeys = [r for r in read_csv(a.manifest) if a.split in ("all", r["split"])]
    truth_all = covered(read_csv(a.truth), *a.span)
    classes = sorted({r["speed_class"] for r in journeys}, key=lambda c: -float(c))
    head = ["source", "lists", "true", "found", "precision", "recall"] + \
        [f"recall {k}" for k in KINDS] + [f"precision {k}" for k in KINDS] + \
        [f"depth err {k} (mm)" for k in KINDS]
    ids = ", ".join(j["journey"] for j in journeys)
    n = len(journeys)

    def table(rows):
        return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + \
            ["| " + " | ".join(r) + " |" for r in rows]

    # 1. The ABA route on both rails: each journey alone per speed class, and fused.
    lists = journey_lists(a.aba, journeys, a.span, {"left", "right"})
    t1, total = [], {}
    for c in classes:
        sc = {}
        for j in journeys:
            if j["speed_class"] == c:
                add(sc, score(truth_all, lists[j["journey"]], a.distance))
        t1.append(["ABA, both rails", f"each alone, {c} km/h"] + defect_rows("", sc)[1:])
        add(total, sc)
    t1.append(["ABA, both rails", f"each alone, all {n}"] + defect_rows("", total)[1:])
    fused = covered(read_csv(os.path.join(a.aba, "fused.csv")), *a.span)
    t1.append(["ABA, both rails", f"{n} fused"] + defect_rows("", score(truth_all, fused, a.distance))[1:])
    twice = [d for d in fused if int(d["journeys"]) >= 2]
    t1.append(["ABA, both rails", f"{n} fused, seen twice or more"] +
              defect_rows("", score(truth_all, twice, a.distance))[1:])
    half = [d for d in fused if 2 * int(d["journeys"]) >= int(d["passes"])]
    t1.append(["ABA, both rails", f"{n} fused, seen on half the passes or more"] +
              defect_rows("", score(truth_all, half, a.distance))[1:])
    # 2. The left rail from each source.
    truth_left = [t for t in truth_all if t["rail"] == "left"]
    t2 = []
    sources = [("ABA", a.aba)] + [labelled(x) for x in a.left]
    for label, folder in sources:
        lists = journey_lists(folder, journeys, a.span, {"left"})
        sc = {}
        for j in journeys:
            add(sc, score(truth_left, lists[j["journey"]], a.distance))
        t2.append([label, f"each alone, all {n}"] + defect_rows("", sc)[1:])
        fused = [d for d in covered(read_csv(os.path.join(folder, "fused.csv")), *a.span)
                 if d["rail"] == "left"]
        t2.append([label, f"{n} fused"] + defect_rows("", score(truth_left, fused, a.distance))[1:])
    for label, path in [labelled(x) for x in a.left_once]:
        found = [d for d in covered(read_csv(path), *a.span) if d["rail"] == "left"]
        t2.append([label, "one"] + defect_rows("", score(truth_left, found, a.distance))[1:])
    lines = [f"Defects: {a.split} journeys {ids}; track {a.span[0]:g}-{a.span[1]:g} m "
             f"({len(truth_all)} true defects, {len(truth_left)} on the left rail). A hit lies "
             f"within {a.distance:g} m of the true centre (of a corrugation patch: of the patch), one "
             "detection per true defect; precision = hits / found, recall = hits / true. Depth "
             "error: median |found - true| of the hits.", "", "Both rails, from the ABA "
             "(rtw-defects on the aligned journeys):", ""] + table(t1) + \
        ["", "Left rail, by the profile searched (the ABA as above; the CNN's estimate; the aligned "
         "trolley reference; the true profile, the detector's own limit):", ""] + table(t2)
    with open(a.csv, "w") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerows(t1 + t2)
    if a.rough and a.rough_truth:
        truth_spec, limit = spectrum(a.rough_truth)
        diffs = {label: {} for label, _ in map(labelled, a.rough)}
        truth_levels = {}
        for label, folder in map(labelled, a.rough):
            for j in journeys:
                est, _ = spectrum(os.path.join(folder, f"{j['journey']}.csv"))
                for sec, levels in est.items():
                    if sec not in truth_spec:
                        continue
                    for wl, v in levels.items():
                        t = truth_spec[sec][wl]
                        if not (math.isnan(v) or math.isnan(t)):
                            diffs[label].setdefault(wl, []).append(v - t)
                            truth_levels.setdefault(wl, {})[sec] = t
        labels = list(diffs)
        rhead = ["wavelength (mm)", "ISO 3095 limit", "truth"] + \
            [f"{l} - truth: mean" for l in labels] + [f"{l}: RMS" for l in labels]
        rrows = []
        for wl in limit:
            tl = truth_levels.get(wl, {})
            row = [f"{1e3 * float(wl):g}", f"{limit[wl]:.1f}",
                   fmt(10 * math.log10(statistics.mean(10 ** (x / 10) for x in tl.values())), 1)
                   if tl else "-"]
            row += [fmt(statistics.mean(diffs[l][wl]), 1) if diffs[l].get(wl) else "-" for l in labels]
            row += [fmt(rms(diffs[l][wl]), 1) if diffs[l].get(wl) else "-" for l in labels]
            rrows.append(row)
        lines += ["", "Roughness of the left rail (rtw-roughness, 20 m sections): third-octave levels "
                  "in dB re 1 um of each estimate against those of the true profile over the same "
                  f"sections of the {n} journeys (truth: energy mean of those sections); mean and "
                  "RMS of the difference over journeys and sections; - where the estimate cannot "
                  "resolve the band.", "", "| " + " | ".join(rhead) + " |", "|" + "---|" * len(rhead)]
        lines += ["| " + " | ".join(r) + " |" for r in rrows]
        if a.roughness_csv:
            with open(a.roughness_csv, "w") as f:
                w = csv.writer(f)
                w.writerow(rhead)
                w.writerows(rrows)
    with open(a.output, "w") as f:
        f.write("\n".join(lines) + "\n")
    if a.readme:
        keep = [0, 1, 4, 5, 6, 7, 8, 9, 15]  # source, lists, precision, recall, per-kind recall, joint depth
        short = [head[i] for i in keep]
        out = ["| " + " | ".join(short) + " |", "|" + "---|" * len(short)]
        out += ["| " + " | ".join(r[i] for i in keep) + " |" for r in t1 + t2]
        if a.rough and a.rough_truth:
            bands = {"400", "200", "100", "50", "25", "12.5", "6.3"}
            rk = [0, 1, 2] + list(range(3, 3 + len(labels)))
            out += ["", "| " + " | ".join(rhead[i] for i in rk) + " |", "|" + "---|" * len(rk)]
            out += ["| " + " | ".join(r[i] for i in rk) + " |" for r in rrows if r[0] in bands]
        with open(a.readme, "w") as f:
            f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
