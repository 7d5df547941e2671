#!/usr/bin/python3
"""The data-efficiency study's table: each method's profile RMSE against the truth on the test
journeys (left rail, pooled over their samples) for each training set, against the seconds of
paired training data.

  efficiency.py --dir work/efficiency --set f25 FILE... --set n1 FILE... --methods wiener cnn_d2 \\
      --reference smooth_oo=work/demo/cmp/smooth_oo --journeys 03 04 --csv efficiency.csv -o efficiency.md

reads DIR/SET/cmp/METHOD/J.truth.json (and .decoder.json, .physics.json where they exist: the
CNNs' ABA from their decoder and from their physics model, against the measured ABA) and
DIR/SET/METHOD.rtwm.log (the wall seconds of training: the sum of its epochs'); with
--lambda-dir, a table of the quarter-car CNN at each --lambdas on the --val-journeys. Writes CSV
(method, training_seconds, rmse_truth_mm, training, fit_seconds, aba_decoder_rmse,
aba_physics_rmse, aba_qcar_rmse: the set's quarter car run on the CNN's profile, from
DIR/SET/cmp/METHOD_qcar/J.qcar.json; a reference's rows carry no training set), beside it efficiency_METHOD.csv
(training_seconds, rmse_truth_mm: one line of the figure each) and the Markdown table.
"""
import argparse
import csv
import json
import math
import os
import sys

import rtwstream

LABELS = {"wiener": "Wiener filter", "cnn_none": "CNN, no physics",
          "cnn_d2": "CNN, second-derivative physics", "cnn_qcar": "CNN, quarter-car physics",
          "smooth_oo": "quarter-car smoother, output-only (no reference data)",
          "oracle": "oracle: Wiener filter fitted on the test journeys (hindsight)"}


def pooled(paths):
    scores = []
    for p in paths:
        if not os.path.exists(p):
            return float("nan")
        with open(p) as f:
            scores.append(json.load(f)[0])
    n = sum(s["count"] for s in scores)
    return math.sqrt(sum(s["count"] * s["rmse"] ** 2 for s in scores) / n) if n else float("nan")


def seconds(path):
    h, d = rtwstream.read(path)
    return len(d) / float(rtwstream.get(h, "rate"))


def fit_seconds(log):
    if not os.path.exists(log):
        return ""
    with open(log) as f:
        return f"{sum(float(r['seconds']) for r in csv.DictReader(f)):.1f}"


def fmt(v, digits=4):
    return "" if isinstance(v, str) or math.isnan(v) else f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", required=True)
    ap.add_argument("--set", action="append", nargs="+", required=True, metavar="NAME FILE")
    ap.add_argument("--methods", nargs="+", required=True)
    ap.add_argument("--reference", action="append", default=[], metavar="NAME=DIR")
    ap.add_argument("--journeys", nargs="+", required=True)
    ap.add_argument("--lambda-dir", help="DIR/cnn_qcar_L/J.ref.json: the lambda check")
    ap.add_argument("--lambdas", nargs="*", default=[])
    ap.add_argument("--val-journeys", nargs="*", default=[])
    ap.add_argument("--csv", required=True)
    ap.add_argument("-o", required=True)
    a = ap.parse_args()
    sets = [(s[0], sum(seconds(p) for p in s[1:])) for s in a.set]
    sets.sort(key=lambda s: s[1])
    rows = []

    def k_qcar(m, name):  # the quarter car run on method m's profile (est/m_qcar)
        d = os.path.join(a.dir, name, "cmp", f"{m}_qcar")
        return pooled([os.path.join(d, f"{j}.qcar.json") for j in a.journeys])

    for m in a.methods:
        for name, secs in sets:
            cmp = os.path.join(a.dir, name, "cmp", m)
            score = lambda kind, k=1: k * pooled(
                [os.path.join(cmp, f"{j}.{kind}.json") for j in a.journeys])
            rows.append({"method": m, "training_seconds": f"{secs:.2f}",
                         "rmse_truth_mm": fmt(score("truth", 1e3)), "training": name,
                         "fit_seconds": fit_seconds(os.path.join(a.dir, name, f"{m}.rtwm.log")),
                         "aba_decoder_rmse": fmt(score("decoder")),
                         "aba_physics_rmse": fmt(score("physics")),
                         "aba_qcar_rmse": fmt(score("physics") if m == "cnn_qcar" else k_qcar(m, name))})
    for ref in a.reference:
        m, d = ref.split("=", 1)
        v = 1e3 * pooled([os.path.join(d, f"{j}.truth.json") for j in a.journeys])
        for _, secs in (sets[0], sets[-1]):
            rows.append({"method": m, "training_seconds": f"{secs:.2f}", "rmse_truth_mm": fmt(v),
                         "training": "", "fit_seconds": "", "aba_decoder_rmse": "",
                         "aba_physics_rmse": "", "aba_qcar_rmse": ""})
    fields = list(rows[0])
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fields, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    base = os.path.splitext(a.csv)[0]
    for m in a.methods + [r.split("=", 1)[0] for r in a.reference]:
        with open(f"{base}_{m}.csv", "w") as f:  # numbers only, for rtw-plot --xy
            f.write("training_seconds,rmse_truth_mm\n")
            for r in rows:
                if r["method"] == m and r["rmse_truth_mm"]:
                    f.write(f"{r['training_seconds']},{r['rmse_truth_mm']}\n")
    by = {(r["method"], r["training"]): r for r in rows}
    out = [f"Test journeys: {len(a.journeys)} ({', '.join(a.journeys)}), left rail. Profile RMSE "
           "against the truth in mm, by the paired training data each method was fitted on "
           "(right rail; validation on the validation journeys).", "",
           "| method | " + " | ".join(f"{n} ({s:.1f} s)" for n, s in sets) + " |",
           "|---|" + "---|" * len(sets)]
    for m in a.methods:
        out.append(f"| {LABELS.get(m, m)} | " +
                   " | ".join(by[(m, n)]["rmse_truth_mm"] or "-" for n, _ in sets) + " |")
    for ref in a.reference:
        m = ref.split("=", 1)[0]
        v = next(r["rmse_truth_mm"] for r in rows if r["method"] == m)
        out.append(f"| {LABELS.get(m, m)} | " + " | ".join(v for _ in sets) + " |")
    out += ["", "The CNNs' ABA against the measured ABA (RMSE, m/s^2): the decoder's / the physics "
            "model's / the set's quarter car run on the CNN's profile, and the wall seconds of "
            "training:", "",
            "| method | " + " | ".join(n for n, _ in sets) + " |", "|---|" + "---|" * len(sets)]
    for m in a.methods:
        if m == "wiener":
            continue
        out.append(f"| {LABELS.get(m, m)} | " + " | ".join(
            f"{by[(m, n)]['aba_decoder_rmse'] or '-'} / {by[(m, n)]['aba_physics_rmse'] or '-'}"
            f" / {by[(m, n)]['aba_qcar_rmse'] or '-'} ({by[(m, n)]['fit_seconds'] or '-'} s)"
            for n, _ in sets) + " |")
    if a.lambda_dir and a.lambdas:
        out += ["", "The quarter-car CNN on one journey (n1) by lambda: profile RMSE against the "
                "trolley on the validation journeys (" + ", ".join(a.val_journeys) + "), left rail, mm:",
                "", "| lambda | " + " | ".join(a.val_journeys) + " |",
                "|---|" + "---|" * len(a.val_journeys)]
        for lam in a.lambdas:
            d = os.path.join(a.lambda_dir, f"cnn_qcar_{lam}")
            out.append(f"| {lam} | " + " | ".join(
                fmt(1e3 * pooled([os.path.join(d, f"{j}.ref.json")])) for j in a.val_journeys) + " |")
    with open(a.o, "w") as f:
        f.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
