#!/usr/bin/python3
"""The study's summary table (results/summary.md and .csv) from rtw-compare --json scores.

Scores are files SCORES/METHOD/JOURNEY.KIND.json with KIND ref (profile against the aligned
trolley reference), truth (profile against the true profile in the same band), decoder and
physics (the CNN's reconstructed ABA against the measured ABA). Per method and speed class the
RMSE over journeys is sqrt(sum(n_i rmse_i^2) / sum(n_i)): the RMSE of all samples together.
"""
import argparse
import csv
import json
import math
import os
import sys

NAMES = {"dint": "(a) double integration",
         "dint_sensor": "(k) double integration, sensor deconvolved", "qcar": "(b) quarter car, fitted, inverted",
         "smooth": "(i) quarter-car smoother (Kalman/RTS), fitted on a training pair",
         "smooth_oo": "(j) the same smoother, output-only: fitted on the training journeys' ABA alone",
         "cnn_nophys": "(c) CNN without the physics term", "cnn": "(d) physics-informed CNN",
         "wiener": "(e) Wiener filter, fitted on the training journeys",
         "oracle": "oracle: the Wiener filter fitted on the test journeys themselves (hindsight)",
         "fwd_d2": "(f) profile -> ABA: second time derivative of the profile",
         "fwd_qcar": "(g) profile -> ABA: quarter car simulated, fitted parameters",
         "fwd_wiener": "(h) profile -> ABA: Wiener filter"}


def pooled(scores):
    n = sum(s["count"] for s in scores)
    if n == 0:
        return float("nan")
    return math.sqrt(sum(s["count"] * s["rmse"] ** 2 for s in scores) / n)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--scores", required=True)
    ap.add_argument("--methods", required=True)
    ap.add_argument("--forward", default="", help="forward (profile -> ABA) methods")
    ap.add_argument("--bands", default="", help="bands LO:HI of the error-by-band table")
    ap.add_argument("--bands-csv", help="where the error-by-band table goes as CSV")
    ap.add_argument("--csv", required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    with open(a.manifest) as f:
        journeys = [r for r in csv.DictReader(f) if r["split"] == "test"]
    classes = sorted({r["speed_class"] for r in journeys}, key=lambda c: -float(c))
    rows = []
    for m in a.methods.split() + a.forward.split():
        row = {"method": m}
        for kind, factor in (("ref", 1e3), ("truth", 1e3), ("decoder", 1), ("physics", 1),
                             ("forward", 1)):
            def load(j):
                p = os.path.join(a.scores, m, f"{j['journey']}.{kind}.json")
                if not os.path.exists(p):
                    return None
                with open(p) as f:
                    return json.load(f)[0]
            loaded = [(j, load(j)) for j in journeys]
            if any(s is None for _, s in loaded):
                continue
            row[f"{kind}_all"] = factor * pooled([s for _, s in loaded])
            if kind in ("decoder", "forward"):
                # The ABA error in % of the measured ABA's RMS (pooled like the RMSE).
                rms = math.sqrt(sum(s["count"] * s["rms_b"] ** 2 for _, s in loaded) /
                                sum(s["count"] for _, s in loaded))
                row[f"{kind}_pct"] = 100 * row[f"{kind}_all"] / rms
            if kind in ("ref", "truth"):
                for c in classes:
                    row[f"{kind}_{c}"] = factor * pooled([s for j, s in loaded if j["speed_class"] == c])
        rows.append(row)
    cols = ["ref_all"] + [f"ref_{c}" for c in classes] + ["truth_all"] + \
           [f"truth_{c}" for c in classes] + ["decoder_all", "decoder_pct", "physics_all",
                                               "forward_all", "forward_pct"]
    for r in rows:
        for c in cols:
            v = r.get(c)
            if v is not None and not math.isfinite(v):
                sys.exit(f"study_summary: error: {r['method']} {c} is not finite")
    tmp = a.csv + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method"] + cols)
        for r in rows:
            w.writerow([r["method"]] + ["" if r.get(c) is None else f"{r[c]:.6g}" for c in cols])
    os.replace(tmp, a.csv)
    fmt = lambda v: "-" if v is None else f"{v:.3f}"
    lines = [f"Test journeys: {len(journeys)} ({', '.join(j['journey'] for j in journeys)}), left rail.",
             "Profile RMSE in mm (band 1-1000 Hz at the journey's speed); ABA RMSE in m/s^2 and in % of the",
             "measured ABA's RMS. Every method runs on the whole journey; scores keep to the aligned span.", "",
             "| method | profile vs trolley | " + " | ".join(f"{c} km/h" for c in classes) +
             " | profile vs truth | " + " | ".join(f"{c} km/h" for c in classes) +
             " | decoder ABA | % of RMS | physics ABA | forward ABA | % of RMS |",
             "|---" * (len(cols) + 1) + "|"]
    for r in rows:
        lines.append(f"| {NAMES.get(r['method'], r['method'])} | " + " | ".join(fmt(r.get(c)) for c in cols) + " |")
    lines += band_table(a, journeys)
    tmp = a.output + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, a.output)


def band_table(a, journeys):
    """The error by band: pooled RMSE of each method's band-passed error (profile methods in mm
    against the trolley, forward ones in m/s^2 against the measured ABA); lines for the .md."""
    bands = a.bands.split()
    if not bands:
        return []
    rows = []
    for m in a.methods.split() + a.forward.split():
        kind, factor = ("fband", 1) if m in a.forward.split() else ("band", 1e3)
        row = [m]
        for b in bands:
            scores = []
            for j in journeys:
                p = os.path.join(a.scores, m, f"{j['journey']}.{kind}_{b.replace(':', '-')}.json")
                with open(p) as f:
                    scores.append(json.load(f)[0])
            v = factor * pooled(scores)
            if not math.isfinite(v):
                sys.exit(f"study_summary: error: {m} band {b} is not finite")
            row.append(v)
        rows.append(row)
    if a.bands_csv:
        tmp = a.bands_csv + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["method"] + [b.replace(":", "-") + " Hz" for b in bands])
            for r in rows:
                w.writerow([r[0]] + [f"{v:.6g}" for v in r[1:]])
        os.replace(tmp, a.bands_csv)
    out = ["", "Error by band (RMSE of the error band-passed by a 4th-order zero-phase Butterworth; "
           "profile in mm, forward ABA in m/s^2):", "",
           "| method | " + " | ".join(f"{b.replace(':', '-')} Hz" for b in bands) + " |",
           "|---" * (len(bands) + 1) + "|"]
    for r in rows:
        out.append(f"| {NAMES.get(r[0], r[0])} | " + " | ".join(f"{v:.3f}" for v in r[1:]) + " |")
    return out


if __name__ == "__main__":
    main()
