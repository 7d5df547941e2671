#!/usr/bin/python3
"""Residual position error and profile error of rtw-align on an rtw-synth data set.

For every journey: the corrected position of each aligned frame (its reported position minus the
correction in the --report JSON: the drift curve, or the rigid shift) against the true position
in truth/journey_NN.rtw at the same time, in the trolley's frame (the trolley's own offset,
truth/parameters.csv, is part of the reference's positions and no alignment can see it); and
the aligned trolley profile (profile_left and profile_right) against the true profile taken
through the study's chain (data/Makefile's truth/NN.rtw), over the aligned frames.

  data/align_accuracy.py --synth data/work/synth --aligned data/work/aligned \\
      --truth data/work/truth [--journeys 01,02] [--json out.json]
      [--rigid data/work/aligned_rigid --markdown alignment.md]

With --rigid (the same journeys aligned with rtw-align --rigid) and --markdown, writes the table
of both modes that docs/study.md shows (data/Makefile's alignment target), with the profile's
floor: the trolley reference sampled at the true positions of the same frames and band-passed like
rtw-align's output (--bandpass, SciPy's sosfiltfilt, which rtw's filter equals), against the
truth: what a perfect alignment would score.
"""
import argparse, csv, json, os, sys

import numpy as np
from scipy import signal

import rtwstream  # python/ on PYTHONPATH (data/Makefile exports it)


def recorded_position(h, d):
    """The position as recorded: rtw-align keeps it as position_recorded (older ones did not)."""
    names = rtwstream.names(h)
    return rtwstream.column(h, d, "position_recorded" if "position_recorded" in names else "position").astype(float)


def corrected_position(h, d, report):
    """The position rtw-align wrote (align_position: corrected), else the recorded one less the
    report's correction, as an older rtw-align left it to the user."""
    if rtwstream.get(h, "align_position") == "corrected":
        return rtwstream.column(h, d, "position").astype(float)
    x = recorded_position(h, d)
    return x - correction(report, x)


def correction(report, x):
    if report.get("mode") != "drift":
        return np.full_like(x, report["shift_m"])
    c = report["drift"]["curve"]
    knots = c["start_m"] + c["spacing_m"] * np.arange(len(c["values_m"]))
    return np.interp(x, knots, c["values_m"])  # constant beyond both ends, as DriftCurve


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synth", required=True)
    ap.add_argument("--aligned", required=True)
    ap.add_argument("--truth", help="the truth chain's NN.rtw (profile scores need it)")
    ap.add_argument("--journeys", help="comma-separated journey numbers (default all)")
    ap.add_argument("--json")
    ap.add_argument("--rigid", help="the same journeys aligned with --rigid, for --markdown")
    ap.add_argument("--markdown", help="write the table of both modes here")
    ap.add_argument("--bandpass", nargs=2, type=float, default=[1, 1000],
                    help="rtw-align's --bandpass (Hz), for the floor")
    a = ap.parse_args()
    rows = measure(a, a.aligned)
    keys = list(rows[0].keys())
    print(" ".join(keys))
    for r in rows:
        print(" ".join("%.2f" % v if isinstance(v, float) else str(v) for v in (r[k] for k in keys)))
    worst = max(r["position_rms_mm"] for r in rows)
    print("worst position RMS %.2f mm" % worst)
    if a.truth:
        print("worst profile RMS %.4f mm" % max(max(r["profile_left_rms_mm"], r["profile_right_rms_mm"]) for r in rows))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    if a.markdown:
        write_markdown(a.markdown, rows, measure(a, a.rigid))


def write_markdown(path, drift, rigid):
    """Per journey and split: residual position error (RMS, peak to peak) of both modes, and the
    aligned trolley profile against the truth (mean of both rails' RMS)."""
    def prof(r):
        return 0.5 * (r["profile_left_rms_mm"] + r["profile_right_rms_mm"])
    out = ["Residual position error after rtw-align against the true positions (mm; RMS and peak "
           "to peak over the aligned frames) and the aligned trolley profile against the true "
           "profile (mm RMS, mean of both rails; the last column: the trolley at the exact true "
           "positions through the same chain, what a perfect alignment would score), per journey "
           "of the default data set.", "",
           "| journey | split | direction | drift RMS | drift p-p | rigid RMS | rigid p-p "
           "| profile, drift | profile, rigid | profile, true positions |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    def floor(r):
        return 0.5 * (r["floor_left_rms_mm"] + r["floor_right_rms_mm"])
    for d, r in zip(drift, rigid):
        out.append("| %s | %s | %s | %.1f | %.1f | %.1f | %.1f | %.4f | %.4f | %.4f |" % (
            d["journey"], d["split"], d["direction"], d["position_rms_mm"], d["position_p2p_mm"],
            r["position_rms_mm"], r["position_p2p_mm"], prof(d), prof(r), floor(d)))
    for split in ("train", "val", "test"):
        ds = [x for x in drift if x["split"] == split]
        rs = [x for x in rigid if x["split"] == split]
        if ds:
            out.append("| all %s | %s | | max %.1f | | max %.1f | | %.4f | %.4f | %.4f |" % (
                split, split, max(x["position_rms_mm"] for x in ds),
                max(x["position_rms_mm"] for x in rs),
                sum(map(prof, ds)) / len(ds), sum(map(prof, rs)) / len(rs),
                sum(map(floor, ds)) / len(ds)))
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def measure(a, aligned_dir):
    with open(os.path.join(a.synth, "manifest.csv")) as f:
        manifest = list(csv.DictReader(f))
    with open(os.path.join(a.synth, "truth", "parameters.csv")) as f:
        trolley = next(float(r[1]) for r in csv.reader(f) if r and r[0] == "trolley_offset")
    wanted = set(a.journeys.split(",")) if a.journeys else None
    rh, rd = rtwstream.read(os.path.join(a.synth, "reference.rtw"))
    ref_x = rtwstream.axis(rh, len(rd))
    rows = []
    for m in manifest:
        j = m["journey"]
        if wanted and j not in wanted:
            continue
        with open(os.path.join(aligned_dir, j + ".json")) as f:
            report = json.load(f)
        h, d = rtwstream.read(os.path.join(aligned_dir, j + ".rtw"))
        t = rtwstream.axis(h, len(d))
        th, td = rtwstream.read(os.path.join(a.synth, "truth", "journey_%s.rtw" % j))
        true_x = np.interp(t, rtwstream.axis(th, len(td)), rtwstream.column(th, td, "position"))
        # The reference at position p shows the rail at p + trolley offset.
        err = corrected_position(h, d, report) + trolley - true_x
        row = {"journey": j, "split": m["split"], "direction": m["direction"],
               "mode": report.get("mode", "rigid"),
               "position_rms_mm": 1e3 * float(np.sqrt(np.mean(err ** 2))),
               "position_mean_mm": 1e3 * float(np.mean(err)),
               "position_p2p_mm": 1e3 * float(err.max() - err.min())}
        if a.truth:
            gh, gd = rtwstream.read(os.path.join(a.truth, j + ".rtw"))
            gt = rtwstream.axis(gh, len(gd))
            for side in ("left", "right"):
                ref = rtwstream.column(h, d, "profile_" + side).astype(float)
                tru = np.interp(t, gt, rtwstream.column(gh, gd, "profile_" + side))
                row["profile_%s_rms_mm" % side] = 1e3 * float(np.sqrt(np.mean((ref - tru) ** 2)))
                # The floor: the reference at the true positions (in its own frame), same chain.
                at = np.interp(true_x - trolley, ref_x, rtwstream.column(rh, rd, "profile_" + side))
                sos = signal.butter(2, a.bandpass, "bandpass", fs=1 / (t[1] - t[0]), output="sos")
                best = signal.sosfiltfilt(sos, at)
                row["floor_%s_rms_mm" % side] = 1e3 * float(np.sqrt(np.mean((best - tru) ** 2)))
        rows.append(row)
    return rows


if __name__ == "__main__":
    main()
