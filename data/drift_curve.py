#!/usr/bin/python3
"""rtw-align's drift curve of one journey as CSV for rtw-convert and rtw-plot (the study's
drift figure): per correlation window, the local shift, the fitted curve and, from the data
set's truth, the true position error (the correction that would be exact), all in mm about the
rigid shift; the window's correlation peak and whether it was accepted.

  drift_curve.py --report aligned/NN.json --aligned aligned/NN.rtw --truth-journey
      synth/truth/journey_NN.rtw --parameters synth/truth/parameters.csv > drift.csv
"""
import argparse, csv, json, os, sys

import numpy as np

import rtwstream  # python/ on PYTHONPATH (data/Makefile exports it)
from align_accuracy import recorded_position  # this folder


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for k in ("report", "aligned", "truth-journey", "parameters"):
        ap.add_argument("--" + k, required=True)
    a = ap.parse_args()
    report = json.load(open(a.report))
    with open(a.parameters) as f:
        trolley = next(float(r[1]) for r in csv.reader(f) if r and r[0] == "trolley_offset")
    h, d = rtwstream.read(a.aligned)
    x = recorded_position(h, d)  # the windows' distances are recorded positions
    t = rtwstream.axis(h, len(d))
    th, td = rtwstream.read(a.truth_journey)
    true_x = np.interp(t, rtwstream.axis(th, len(td)), rtwstream.column(th, td, "position"))
    order = np.argsort(x)
    rigid = report["shift_m"]
    ws = report["drift"]["windows"]
    dist = np.array([w["distance_m"] for w in ws])
    # The exact correction at each window: reported minus true position, trolley frame.
    times = np.interp(dist, x[order], t[order])
    cols = {"local_shift": [w["shift_m"] for w in ws], "fitted": [w["fitted_m"] for w in ws],
            "true": dist + trolley - np.interp(times, t, true_x)}
    # rtw-plot draws lines between samples only where they are dense: the windows (one per hop)
    # are joined linearly on a 5 cm grid.
    grid = np.arange(dist[0], dist[-1], 0.05)
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(["distance", "local_shift", "fitted", "true", "peak", "accepted"])
    series = [1e3 * (np.interp(grid, dist, np.asarray(v, float)) - rigid) for v in cols.values()]
    peak = np.interp(grid, dist, [w["peak"] for w in ws])
    nearest = np.clip(np.searchsorted(dist, grid), 0, len(ws) - 1)
    for k, g in enumerate(grid):
        out.writerow(["%.4f" % g] + ["%.3f" % s[k] for s in series] +
                     ["%.4f" % peak[k], 1 if ws[nearest[k]]["accepted"] else 0])

if __name__ == "__main__":
    main()
