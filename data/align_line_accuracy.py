#!/usr/bin/python3
"""rtw-align's accuracy on each pass of an rtw-synth --line journey, against the passage truth.

For every pass in rtw-align's report (several references, every frame written): the corrected
position of each aligned frame (its recorded position minus the pass's correction: the drift
curve, or the rigid shift) against the true position at the same time (truth/passage_NN.rtw),
in the trolley's frame (the segment's trolley_offset, segments.csv); the aligned trolley profile
(profile_left, profile_right, non-NaN over the pass's kept frames) against the true profile
(truth/profile_NN.rtw) taken through the same chain as data/Makefile's truth (sampled at the
true position of every journey frame, band-passed zero-phase, resampled to the aligned rate),
computed here with NumPy and SciPy; the floor: the trolley reference sampled at the true
positions through the same chain (what a perfect alignment would score); and the frames the
report says moved backwards (left out of the correlation) and its low_confidence flag.

  data/align_line_accuracy.py --synth DIR --aligned aligned.rtw --report align.json
      [--bandpass 1 1000] [--json out.json]
      [--max-position-rms-mm X] [--max-profile-rms-mm Y] [--require-confident]

With the --max-* options (and --require-confident) it exits 1 if a segment was not aligned or a
pass breaks a bound: the check of tests/programs/align_line_accuracy.sh.
"""
import argparse, csv, json, os, sys

import numpy as np
from scipy import signal

import rtwstream  # python/ on PYTHONPATH (data/Makefile exports it)

from align_accuracy import corrected_position  # this folder


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synth", required=True, help="the rtw-synth --line data set")
    ap.add_argument("--aligned", required=True, help="rtw-align's output (every frame)")
    ap.add_argument("--report", required=True, help="rtw-align's --report")
    ap.add_argument("--bandpass", nargs=2, type=float, default=[1, 1000])
    ap.add_argument("--json")
    ap.add_argument("--max-position-rms-mm", type=float)
    ap.add_argument("--max-profile-rms-mm", type=float)
    ap.add_argument("--require-confident", action="store_true")
    a = ap.parse_args()

    with open(a.report) as f:
        report = json.load(f)
    with open(os.path.join(a.synth, "segments.csv")) as f:
        segments = {r["file"]: r for r in csv.DictReader(f)}
    h, d = rtwstream.read(a.aligned)
    t = rtwstream.axis(h, len(d))
    rate = float(rtwstream.get(h, "rate"))
    rows, failures = [], []
    for s in report["segments"]:
        ref = os.path.basename(s["reference"])
        seg = segments[ref]
        nn = seg["segment"].zfill(2)
        if s["status"] != "aligned":
            failures.append("segment %s: %s" % (nn, s["status"]))
            rows.append({"segment": nn, "status": s["status"]})
            continue
        r = s["report"]
        lo, hi = s["frame_first"], s["frame_last"] + 1
        kept = np.flatnonzero(np.isfinite(rtwstream.column(h, d, "profile_left")[lo:hi])) + lo
        x = corrected_position(h, d, r)[kept]
        ph, pd = rtwstream.read(os.path.join(a.synth, "truth", "passage_%s.rtw" % nn))
        pt = rtwstream.axis(ph, len(pd))
        px = rtwstream.column(ph, pd, "position")
        true_x = np.interp(t[kept], pt, px)
        trolley = float(seg["trolley_offset"])
        # The reference at position p shows the rail at p + trolley offset.
        err = x + trolley - true_x
        row = {"segment": nn, "status": "aligned", "mode": r.get("mode"),
               "low_confidence": bool(r.get("low_confidence")),
               "frames_held": hi - lo, "frames_kept": int(len(kept)),
               "frames_reversed": int(r.get("frames_reversed", 0)),
               "position_rms_mm": 1e3 * float(np.sqrt(np.mean(err ** 2))),
               "position_max_mm": 1e3 * float(np.max(np.abs(err))),
               "position_mean_mm": 1e3 * float(np.mean(err))}
        row["reversed_fraction"] = row["frames_reversed"] / row["frames_held"]
        # The truth through the study's chain: at the true position of every journey frame of
        # the passage (inside the truth profile's span), band-passed, resampled to the aligned
        # rate, onto the aligned frames' times.
        gh, gd = rtwstream.read(os.path.join(a.synth, "truth", "profile_%s.rtw" % nn))
        gx = rtwstream.axis(gh, len(gd))
        inside = (px >= gx[0]) & (px <= gx[-1])
        i0, i1 = np.flatnonzero(inside)[[0, -1]]
        prate = float(rtwstream.get(ph, "rate"))
        up, down = rational(prate, rate)
        sos = signal.butter(2, a.bandpass, "bandpass", fs=prate, output="sos")
        tt = pt[i0] + np.arange(-(-(i1 + 1 - i0) * up // down)) / rate
        rh, rd = rtwstream.read(os.path.join(a.synth, ref))
        rx = rtwstream.axis(rh, len(rd))
        for side in ("left", "right"):
            def chain(values):
                return signal.resample_poly(signal.sosfiltfilt(sos, values), up, down)
            truth = chain(np.interp(px[i0:i1 + 1], gx, rtwstream.column(gh, gd, "profile_" + side)))
            floor = chain(np.interp(px[i0:i1 + 1] - trolley, rx,
                                    rtwstream.column(rh, rd, "profile_" + side)))
            at = np.interp(t[kept], tt, truth)
            aligned = rtwstream.column(h, d, "profile_" + side)[kept]
            row["profile_%s_rms_mm" % side] = 1e3 * float(np.sqrt(np.mean((aligned - at) ** 2)))
            row["floor_%s_rms_mm" % side] = 1e3 * float(
                np.sqrt(np.mean((np.interp(t[kept], tt, floor) - at) ** 2)))
        row["profile_rms_mm"] = 0.5 * (row["profile_left_rms_mm"] + row["profile_right_rms_mm"])
        row["floor_rms_mm"] = 0.5 * (row["floor_left_rms_mm"] + row["floor_right_rms_mm"])
        rows.append(row)
        if a.max_position_rms_mm is not None and row["position_rms_mm"] > a.max_position_rms_mm:
            failures.append("segment %s: position error %.2f mm RMS > %g" % (
                nn, row["position_rms_mm"], a.max_position_rms_mm))
        if a.max_profile_rms_mm is not None and row["profile_rms_mm"] > a.max_profile_rms_mm:
            failures.append("segment %s: profile error %.4f mm RMS > %g" % (
                nn, row["profile_rms_mm"], a.max_profile_rms_mm))
        if a.require_confident and (row["low_confidence"] or row["frames_reversed"]):
            failures.append("segment %s: low_confidence, %d frames reversed" % (
                nn, row["frames_reversed"]))

    keys = ["segment", "status", "mode", "low_confidence", "frames_held", "frames_reversed",
            "reversed_fraction", "position_rms_mm", "position_max_mm", "profile_rms_mm",
            "floor_rms_mm"]
    print(" ".join(keys))
    for r in rows:
        print(" ".join(fmt(r.get(k, "-")) for k in keys))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    for m in failures:
        print("align_line_accuracy: " + m, file=sys.stderr)
    checking = a.max_position_rms_mm is not None or a.max_profile_rms_mm is not None
    return 1 if failures and (checking or a.require_confident) else 0


def rational(a, b):
    """up, down with b / a = up / down (the rates of rtw-synth and the study: 20625 -> 2667)."""
    from fractions import Fraction
    f = Fraction(b / a).limit_denominator(100000)
    return f.numerator, f.denominator


def fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "%.4f" % v if abs(v) < 0.1 else "%.2f" % v
    return str(v)


if __name__ == "__main__":
    sys.exit(main())
