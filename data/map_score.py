#!/usr/bin/python3
"""The track map from many passes (rtw-map), scored against the truth: results/map.md, map.csv.

  map_score.py --synth S --method cnn=DIR [--method wiener=DIR ...] --journeys 03 04 ... \
      --out DIR [--csv map.csv] [-o map.md]

For each method (its estimates of the test journeys: profile, profile_valid, profile_sd at the
recorded positions, as the study's trust/ runs write them) and each group of passes (every test
journey alone; consecutive pairs; consecutive fours; all of them), rtw-map (on PATH) registers
the group's passes to its first and fuses them; the map, on the first pass's recorded
positions, is put on the true track by that journey's own recorded-to-true position relation
(the synthetic truth: the scoring's only use of a true position), and its left-rail profile is
compared with the true profile in the band common to every speed, 0.02-3 m (zero-phase
second-order Butterworth on the 2 mm grid), over the points every pass of the group covers
validly, 3 m in from either end. The baselines: the plain mean of the same passes at their true
positions (the positions no rtw-map run sees), and the oracle: the same with the weights that the
true errors' covariance makes best. RMSE in mm, the mean over the groups of a size.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

import numpy as np
from scipy import signal

import rtwstream

SPACING = 0.002
BAND = (0.02, 3.0)  # m
TRIM = 3.0  # m
MIN_SPEED = 1.0


def true_of_recorded(est_path, truth_path):
    """The true position as a function of the journey's recorded one (moving frames)."""
    h, d = rtwstream.read(est_path)
    t = rtwstream.axis(h, len(d))
    rec = rtwstream.column(h, d, "position")
    moving = np.abs(rtwstream.column(h, d, "speed")) >= MIN_SPEED
    th, td = rtwstream.read(truth_path)
    true = np.interp(t, rtwstream.axis(th, len(td)), rtwstream.column(th, td, "position"))
    order = np.argsort(rec[moving])
    return rec[moving][order], true[moving][order]


def band(z):
    sos = signal.butter(2, [1 / BAND[1], 1 / BAND[0]], "bandpass", fs=1 / SPACING, output="sos")
    return signal.sosfiltfilt(sos, z)


class Truth:
    def __init__(self, synth):
        h, d = rtwstream.read(os.path.join(synth, "truth", "profile.rtw"))
        self.x = rtwstream.axis(h, len(d))
        self.z = rtwstream.column(h, d, "profile_left")

    def at(self, x):
        return np.interp(x, self.x, self.z)


def span_error(z, truth, keep):
    """RMSE (mm) of band(z) against band(truth) over `keep`, trimmed TRIM at each end of it."""
    idx = np.flatnonzero(keep)
    if len(idx) == 0:
        return np.nan
    n = int(TRIM / SPACING)
    inner = np.zeros_like(keep)
    inner[idx[0] + n:idx[-1] - n] = True
    inner &= keep
    e = band(z) - band(truth)
    return 1e3 * float(np.sqrt(np.mean(e[inner] ** 2)))


def fused_error(paths, synth_truth, truth_journeys, out, options):
    cmd = ["rtw-map", *options, *paths, "--report", out + ".json", "-o", out]
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    h, d = rtwstream.read(out)
    y = rtwstream.axis(h, len(d))
    rec, true = true_of_recorded(paths[0], truth_journeys[0])
    x = np.interp(y, rec, true)
    z = rtwstream.column(h, d, "profile")
    with open(out + ".json") as f:
        used = sum(p["status"] != "left out" for p in json.load(f)["passes"])
    keep = (rtwstream.column(h, d, "passes") == used) & (y >= rec[0]) & (y <= rec[-1])
    return span_error(z, synth_truth.at(x), keep), len(paths) - used


def plain_mean_error(paths, synth_truth, truth_journeys):
    """The passes at their true positions, averaged on one 2 mm grid where all are valid."""
    grids = []
    for p, tj in zip(paths, truth_journeys):
        h, d = rtwstream.read(p)
        t = rtwstream.axis(h, len(d))
        th, td = rtwstream.read(tj)
        x = np.interp(t, rtwstream.axis(th, len(td)), rtwstream.column(th, td, "position"))
        ok = (np.abs(rtwstream.column(h, d, "speed")) >= MIN_SPEED)
        if "profile_valid" in rtwstream.names(h):
            ok &= rtwstream.column(h, d, "profile_valid") > 0.5
        order = np.argsort(x[ok])
        grids.append((x[ok][order], rtwstream.column(h, d, "profile")[ok][order]))
    lo = max(g[0][0] for g in grids)
    hi = min(g[0][-1] for g in grids)
    xg = np.arange(np.ceil(lo / SPACING), np.floor(hi / SPACING)) * SPACING
    z = np.array([np.interp(xg, gx, gz) for gx, gz in grids])
    truth = synth_truth.at(xg)
    keep = np.ones(len(xg), bool)
    plain = span_error(z.mean(axis=0), truth, keep)
    if len(paths) == 1:
        return plain, plain
    # The information limit of one weight per pass: the weights that minimise the error's
    # variance given its true covariance over the passes (hindsight: the truth's errors).
    errors = np.array([band(p) for p in z]) - band(truth)
    w = np.linalg.solve(np.cov(errors), np.ones(len(paths)))
    CORRELATIONS[tuple(paths)] = np.corrcoef(errors)
    return plain, span_error(w @ z / w.sum(), truth, keep)


CORRELATIONS = {}  # the passes' error correlations, by group (plain_mean_error)


def correlation_line(name, paths, speeds):
    """The range of the error correlations of the group's pairs, all and at one speed."""
    c = CORRELATIONS[tuple(paths)]
    pairs = [(i, k) for i in range(len(paths)) for k in range(i + 1, len(paths))]
    same = [c[i, k] for i, k in pairs if speeds[i] == speeds[k]]
    every = [c[i, k] for i, k in pairs]
    return ("%s, all %d passes: their errors (0.02-3 m, at the true positions) correlate by "
            "%.2f to %.2f, by %.2f to %.2f between passes at one speed." % (
                name, len(paths), min(every), max(every), min(same), max(same)))


# Changes put into the later passes at true positions (m), depth (m, + deeper) and length (m):
# raised-cosine dips on plain track, as a squat or a weld appearing or a joint dipping further.
CHANGES = [(12, 1e-4, 0.3), (27, 2e-4, 0.3), (37, 1e-4, 1.0), (57, 2e-4, 1.0),
           (67, 2e-4, 0.03), (82, 4e-4, 0.03), (92, 3e-4, 0.1)]


def with_changes(path, truth_journey, out):
    """The pass with CHANGES added at its frames' true positions (as if it followed them)."""
    h, d = rtwstream.read(path)
    t = rtwstream.axis(h, len(d))
    th, td = rtwstream.read(truth_journey)
    x = np.interp(t, rtwstream.axis(th, len(td)), rtwstream.column(th, td, "position"))
    col = rtwstream.names(h).index("profile")
    d = d.copy()
    for c, depth, length in CHANGES:
        u = (x - c) / length
        d[:, col] -= np.where(np.abs(u) < 0.5, depth * 0.5 * (1 + np.cos(2 * np.pi * u)), 0)
    rtwstream.write(out, h, d)


def changes_of(before, after, out):
    """rtw-map --compare's list and the km compared (its difference's valid points)."""
    subprocess.run(["rtw-map", "--compare", before, after, "--difference", out + ".diff.rtw",
                    "--report", out + ".json", "-o", out], check=True, stderr=subprocess.DEVNULL)
    with open(out) as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    h, d = rtwstream.read(out + ".diff.rtw")
    km = float(np.sum(rtwstream.column(h, d, "difference_valid") > 0.5)) * SPACING / 1000
    return rows, km


def change_study(name, folder, journeys, tj, out):
    """Disjoint halves of the passes mapped and compared: unchanged (false alarms per km), and
    with CHANGES in the later half (recall, precision, depth error), five splits."""
    n = len(journeys) // 2
    found = {"km": 0.0, "false": 0, "true": 0, "hits": 0, "listed": 0, "depth_err": []}
    for r in range(5):
        order = journeys[r:] + journeys[:r]
        a, b = order[:n], order[n:2 * n]
        base = os.path.join(out, "%s_split%d" % (name, r))
        A, B, C = base + "_a.rtw", base + "_b.rtw", base + "_b_changed.rtw"
        subprocess.run(["rtw-map", *[os.path.join(folder, j + ".rtw") for j in a], "-o", A], check=True)
        subprocess.run(["rtw-map", *[os.path.join(folder, j + ".rtw") for j in b], "-o", B], check=True)
        changed = []
        for j in b:
            changed.append(base + "_%s_changed_pass.rtw" % j)
            with_changes(os.path.join(folder, j + ".rtw"), tj[j], changed[-1])
        subprocess.run(["rtw-map", *changed, "-o", C], check=True)
        rows, km = changes_of(A, B, base + "_unchanged.csv")
        found["km"] += km
        found["false"] += len(rows)
        # The injected changes in A's frame: A's first journey's true position to recorded.
        rec, true = true_of_recorded(os.path.join(folder, a[0] + ".rtw"), tj[a[0]])
        rows, _ = changes_of(A, C, base + "_changed.csv")
        found["listed"] += len(rows)
        for c, depth, length in CHANGES:
            at = float(np.interp(c, true, rec))
            near = [r for r in rows if abs(r["position"] - at) <= max(length, 0.3)]
            found["true"] += 1
            key = "deep" if depth >= 2e-4 else "shallow"
            found["true_" + key] = found.get("true_" + key, 0) + 1
            if near:
                found["hits"] += 1
                found["hits_" + key] = found.get("hits_" + key, 0) + 1
                best = max(near, key=lambda r: r["score"])
                found["depth_err"].append(abs(best["depth_change"] - depth))
        found["false_changed"] = found.get("false_changed", 0) + sum(
            1 for r in rows if not any(abs(r["position"] - float(np.interp(c, true, rec))) <= max(l, 0.3)
                                       for c, _, l in CHANGES))
    return {"method": name, "km_compared": found["km"],
            "false_per_km": found["false"] / found["km"],
            "recall": found["hits"] / found["true"],
            "recall_0.1mm": found.get("hits_shallow", 0) / found["true_shallow"],
            "recall_0.2mm_up": found.get("hits_deep", 0) / found["true_deep"],
            "precision": (found["listed"] - found["false_changed"]) / max(1, found["listed"]),
            "median_depth_err_mm": 1e3 * float(np.median(found["depth_err"])) if found["depth_err"] else float("nan")}


def groups(journeys):
    out = {1: [[j] for j in journeys]}
    for size in (2, 4):
        out[size] = [journeys[i:i + size] for i in range(0, len(journeys) - size + 1, size)]
    out[len(journeys)] = [list(journeys)]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synth", required=True)
    ap.add_argument("--method", action="append", required=True, help="NAME=DIR")
    ap.add_argument("--journeys", nargs="+", required=True)
    ap.add_argument("--out", required=True, help="where the maps are written")
    ap.add_argument("--map-options", default="", help="rtw-map's options, one string")
    ap.add_argument("--csv")
    ap.add_argument("-o", "--output", default="-")
    a = ap.parse_args()
    truth = Truth(a.synth)
    tj = {j: os.path.join(a.synth, "truth", "journey_%s.rtw" % j) for j in a.journeys}
    with open(os.path.join(a.synth, "manifest.csv")) as f:
        speed = {r["journey"]: r["speed_class"] for r in csv.DictReader(f)}
    rows, notes = [], []
    for spec in a.method:
        name, folder = spec.split("=", 1)
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        for size, gs in groups(a.journeys).items():
            fused, plain, oracle, left_out = [], [], [], 0
            for g in gs:
                paths = [os.path.join(folder, j + ".rtw") for j in g]
                out = os.path.join(a.out, name, "-".join(g) + ".rtw")
                error, lost = fused_error(paths, truth, [tj[j] for j in g], out,
                                          a.map_options.split())
                fused.append(error)
                left_out += lost
                p, o = plain_mean_error(paths, truth, [tj[j] for j in g])
                plain.append(p), oracle.append(o)
            rows.append({"method": name, "passes": size, "groups": len(gs), "left_out": left_out,
                         "fused_mm": float(np.mean(fused)), "plain_true_mm": float(np.mean(plain)),
                         "oracle_weights_mm": float(np.mean(oracle))})
        every = [os.path.join(folder, j + ".rtw") for j in a.journeys]
        notes.append(correlation_line(name, every, [speed[j] for j in a.journeys]))
        single = next(r["fused_mm"] for r in rows if r["method"] == name and r["passes"] == 1)
        for r in rows:
            if r["method"] == name:
                r["fused_over_single"] = r["fused_mm"] / single
    change_rows = []
    for spec in a.method:
        name, folder = spec.split("=", 1)
        change_rows.append(change_study(name, folder, a.journeys, tj, os.path.join(a.out, name)))
    if a.csv:
        with open(a.csv.replace(".csv", "_changes.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(change_rows[0]))
            w.writeheader()
            w.writerows(change_rows)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    lines = [
        "Track map of the test journeys %s (left rail), against the truth in 0.02-3 m (RMSE, mm; "
        "the mean over the groups of consecutive passes of a size). rtw-map: registered to the "
        "group's first pass by rtw-map itself, from the recorded positions; plain mean: the same "
        "passes at their true positions; oracle weights: the same, one weight per pass from the "
        "true errors' covariance (hindsight: the limit of weighting passes)." % ", ".join(a.journeys),
        "",
        "| method | passes | groups | left out | rtw-map (mm) | rtw-map / one pass "
        "| plain mean at true positions (mm) | oracle weights (mm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append("| %s | %d | %d | %d | %.4f | %.2f | %.4f | %.4f |" % (
            r["method"], r["passes"], r["groups"], r["left_out"], r["fused_mm"],
            r["fused_over_single"], r["plain_true_mm"], r["oracle_weights_mm"]))
    lines += ["", "Changes (rtw-map --compare) between maps of disjoint halves of the passes (%d "
              "passes each, five splits): unchanged, and with %d changes of 0.1-0.4 mm over "
              "0.03-1 m put into the later half at their true positions (%s)." % (
                  len(a.journeys) // 2, len(CHANGES),
                  ", ".join("%g mm over %g m" % (1e3 * d, l) for _, d, l in CHANGES)),
              "",
              "| method | km compared | false alarms per km | recall | recall, 0.1 mm | recall, 0.2-0.4 mm "
              "| precision | median depth error (mm) |",
              "|---|---|---|---|---|---|---|---|"]
    for r in change_rows:
        lines.append("| %s | %.2f | %.1f | %.2f | %.2f | %.2f | %.2f | %.3f |" % (
            r["method"], r["km_compared"], r["false_per_km"], r["recall"], r["recall_0.1mm"],
            r["recall_0.2mm_up"], r["precision"], r["median_depth_err_mm"]))
    text = "\n".join(lines + [""] + notes) + "\n"
    if a.output == "-":
        sys.stdout.write(text)
    else:
        with open(a.output, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
