#!/usr/bin/python3
"""How far a method's trust channels can be trusted: results/trust.csv, one row per
method, from its estimates of the test journeys (profile, profile_valid, profile_sd), the truth
and the aligned span, and the same for the 3 s pieces.

  trust_score.py --method dint --est est/dint --truth truth --aligned aligned --journeys 03 04 \
      [--pieces pieces/dint] [--csv results/trust.csv] [--markdown results/trust.md]

Per method, pooled over the test journeys (left rail, against the truth):
  margin_before_s, margin_after_s  the method's extent (its header's trust_profile), in s
  valid_fraction   valid samples / samples of the moving part (speed >= --min-speed)
  rmse_valid_mm    RMSE over every valid sample of the whole journey
  rmse_span_mm     RMSE over the valid samples of the aligned span (the study table's span)
  coverage90       the fraction of valid samples with |error| <= 1.645 SD, averaged over the
                   0.5 s windows (a window counts once, whatever its length): 0.90 expected for a
                   Gaussian error whose SD the channel predicts
  sd_error_corr    the correlation of the window's RMS SD with its RMS error, over every
                   0.5 s window of valid samples
  max_error_sd     the largest |error| / SD of a valid sample
  sd_corr_ceiling  the correlation sd_error_corr would reach if the SD were exactly right: the
                   same correlation with an error drawn with the predicted SD and the actual
                   error's spectrum (the error's phases randomised, 20 draws, seed 1). A 0.5 s
                   window holds a cycle or two of an error whose power lies at 1-2 Hz, so its
                   RMS scatters by tens of % about the SD: where the SD varies little, no SD
                   correlates with it
  short_valid_fraction  the valid fraction of the 3 s pieces (each piece run alone), worst piece
  short_rmse_ratio      RMSE over the pieces' valid samples / RMSE of the same samples' error in
                        the whole journey's estimate, over all pieces
A method without an SD channel gets NaN in the SD columns.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np

import rtwstream

WINDOW = 0.5
Z90 = 1.6448536269514722


def on_grid(header, data, name, t0, rate, n):
    """The channel sampled on frames t0 + i / rate, i < n (NaN outside the stream)."""
    col = rtwstream.column(header, data, name)
    start = float(rtwstream.get(header, "start", 0) or 0)
    off = int(round((start - t0) * rate))
    out = np.full(n, np.nan)
    lo, hi = max(0, off), min(n, off + len(col))
    if hi > lo:
        out[lo:hi] = col[lo - off:hi - off]
    return out


def journey_errors(est_path, truth_path, aligned_path, min_speed):
    h, d = rtwstream.read(est_path)
    rate = float(rtwstream.get(h, "rate"))
    t0 = float(rtwstream.get(h, "start", 0) or 0)
    n = len(d)
    names = rtwstream.names(h)
    est = rtwstream.column(h, d, "profile")
    valid = rtwstream.column(h, d, "profile_valid") == 1 if "profile_valid" in names else np.ones(n, bool)
    sd = rtwstream.column(h, d, "profile_sd") if "profile_sd" in names else np.full(n, np.nan)
    speed = rtwstream.column(h, d, "speed") if "speed" in names else np.full(n, np.inf)
    th, td = rtwstream.read(truth_path)
    truth = on_grid(th, td, "profile_left", t0, rate, n)
    ah, ad = rtwstream.read(aligned_path)
    span = ~np.isnan(on_grid(ah, ad, "profile_left", t0, rate, n))
    err = est - truth
    scored = valid & np.isfinite(err)
    margins = (float("nan"), float("nan"))
    key = rtwstream.get(h, "trust_profile") or ""
    if " samples)" in key:
        before, after = key.split("(", 1)[1].split(" samples)")[0].split(" and ")
        margins = (int(before) / rate, int(after) / rate)
    return {"margins": margins, "err": err, "truth": truth, "sd": sd, "valid": valid, "scored": scored, "span": span,
            "moving": speed >= min_speed, "rate": rate, "t0": t0}


def windows(j):
    """(rms error, rms sd, coverage) of each 0.5 s window whose samples are all scored."""
    w = max(1, int(round(WINDOW * j["rate"])))
    out = []
    for a in range(0, len(j["err"]) - w + 1, w):
        s = slice(a, a + w)
        if not j["scored"][s].all():
            continue
        e, sd = j["err"][s], j["sd"][s]
        out.append((math.sqrt(np.mean(e * e)), math.sqrt(np.mean(sd * sd)),
                    np.mean(np.abs(e) <= Z90 * sd)))
    return out


def ceiling(journeys, draws=20):
    """sd_error_corr for errors drawn with the predicted SD and the actual error's spectrum."""
    rng = np.random.default_rng(1)
    corr = []
    for _ in range(draws):
        e_w, s_w = [], []
        for j in journeys:
            ok = j["scored"]
            if ok.sum() < 16:
                continue
            e = np.where(ok, j["err"], 0.0)
            spec = np.fft.rfft(e)
            z = np.fft.irfft(np.abs(spec) * np.exp(2j * np.pi * rng.random(len(spec))), len(e))
            z /= math.sqrt(np.mean(z[ok] ** 2))
            sim = dict(j, err=z * j["sd"])
            for w in windows(sim):
                e_w.append(w[0])
                s_w.append(w[1])
        corr.append(np.corrcoef(s_w, e_w)[0, 1])
    return float(np.mean(corr))


def rms(x):
    return math.sqrt(np.mean(x * x)) if len(x) else float("nan")


def score(args):
    journeys = [journey_errors(os.path.join(args.est, f"{j}.rtw"),
                               os.path.join(args.truth, f"{j}.rtw"),
                               os.path.join(args.aligned, f"{j}.rtw"), args.min_speed)
                for j in args.journeys]
    moving = sum(int(j["moving"].sum()) for j in journeys)
    valid_moving = sum(int((j["moving"] & j["valid"]).sum()) for j in journeys)
    all_err = np.concatenate([j["err"][j["scored"]] for j in journeys])
    span_err = np.concatenate([j["err"][j["scored"] & j["span"]] for j in journeys])
    win = [w for j in journeys for w in windows(j)]
    e_w = np.array([w[0] for w in win])
    s_w = np.array([w[1] for w in win])
    has_sd = len(win) > 0 and np.all(np.isfinite(s_w))
    ratio = max(float(np.max(np.abs(j["err"][j["scored"]]) / j["sd"][j["scored"]]))
                for j in journeys) if has_sd else float("nan")
    row = {"method": args.method,
           "margin_before_s": journeys[0]["margins"][0], "margin_after_s": journeys[0]["margins"][1],
           "valid_fraction": valid_moving / moving if moving else float("nan"),
           "rmse_valid_mm": 1e3 * rms(all_err), "rmse_span_mm": 1e3 * rms(span_err),
           "coverage90": float(np.mean([w[2] for w in win])) if has_sd else float("nan"),
           "sd_error_corr": float(np.corrcoef(s_w, e_w)[0, 1]) if has_sd else float("nan"),
           "max_error_sd": ratio,
           "sd_corr_ceiling": ceiling(journeys) if has_sd else float("nan")}
    row.update(short_pieces(args, journeys))
    return row


def short_pieces(args, journeys):
    """The pieces PIECES/JJ_K.rtw, each an estimate of the piece of journey JJ run alone."""
    if not args.pieces:
        return {"short_valid_fraction": float("nan"), "short_rmse_ratio": float("nan")}
    worst, piece_sq, whole_sq = 1.0, 0.0, 0.0
    for jname, j in zip(args.journeys, journeys):
        k = 0
        while os.path.exists(os.path.join(args.pieces, f"{jname}_{k}.rtw")):
            h, d = rtwstream.read(os.path.join(args.pieces, f"{jname}_{k}.rtw"))
            k += 1
            rate = float(rtwstream.get(h, "rate"))
            off = int(round((float(rtwstream.get(h, "start", 0) or 0) - j["t0"]) * rate))
            est = rtwstream.column(h, d, "profile")
            names = rtwstream.names(h)
            valid = (rtwstream.column(h, d, "profile_valid") == 1 if "profile_valid" in names
                     else np.ones(len(d), bool))
            idx = np.arange(len(d)) + off
            inside = (idx >= 0) & (idx < len(j["err"]))
            if not np.all(np.isfinite(est)):
                worst = 0.0
            worst = min(worst, float(np.mean(valid)))
            idx, est, valid = idx[inside], est[inside], valid[inside]
            whole_err = j["err"][idx]
            ok = valid & np.isfinite(whole_err) & np.isfinite(est)
            piece_sq += float(np.sum((est[ok] - j["truth"][idx][ok]) ** 2))
            whole_sq += float(np.sum(whole_err[ok] ** 2))
    return {"short_valid_fraction": worst,
            "short_rmse_ratio": math.sqrt(piece_sq / whole_sq) if whole_sq > 0 else float("nan")}


COLUMNS = ["method", "margin_before_s", "margin_after_s", "valid_fraction", "rmse_valid_mm", "rmse_span_mm", "coverage90",
           "sd_error_corr", "max_error_sd", "sd_corr_ceiling", "short_valid_fraction",
           "short_rmse_ratio"]


HEADINGS = ["method", "margin before (s)", "margin after (s)", "valid fraction of the moving part", "RMSE, valid samples, whole journey (mm)",
            "RMSE, valid samples, aligned span (mm)", "coverage of +-1.645 SD",
            "correlation SD ~ 0.5 s error", "max abs(error) / SD",
            "correlation if the SD were exact",
            "3 s pieces: valid fraction (worst piece)", "3 s pieces: RMSE / whole journey's"]


def table(rows_files, csv_path):
    """The rows of the methods' CSVs as results/trust.csv and a markdown table (stdout)."""
    from study_summary import NAMES
    rows = []
    for path in rows_files:
        with open(path) as f:
            rows.extend(csv.DictReader(f))
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    print("Trust channels, test journeys, left rail, against the truth (profile_valid, profile_sd;"
          " the SD model of each method fitted by rtw-calibrate on the training and validation"
          " journeys' left rail against the trolley; the smoothers' their own posterior SD,"
          " calibrated on the fitting pair (i) or on the ABA alone (j))."
          " Targets: valid fraction >= 0.95, coverage"
          " 0.85-0.95, correlation >= 0.6, max abs(error) / SD <= 10; pieces valid >= 0.80,"
          " RMSE ratio <= 1.5.")
    print()
    print("| " + " | ".join(HEADINGS) + " |")
    print("|" + "---|" * len(HEADINGS))
    for r in rows:
        cells = [NAMES.get(r["method"], r["method"])]
        for c in COLUMNS[1:]:
            v = float(r[c])
            cells.append("-" if math.isnan(v) else f"{v:.3f}" if c.endswith("_mm") else f"{v:.2f}")
        print("| " + " | ".join(cells) + " |")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--table", action="store_true",
                   help="combine the methods' CSVs (positional) into --csv and a markdown table")
    p.add_argument("rows", nargs="*")
    p.add_argument("--method")
    p.add_argument("--est")
    p.add_argument("--truth")
    p.add_argument("--aligned")
    p.add_argument("--journeys", nargs="+")
    p.add_argument("--pieces")
    p.add_argument("--min-speed", type=float, default=1.0)
    p.add_argument("--csv", help="append the row to this CSV (written with a header if new)")
    args = p.parse_args()
    if args.table:
        if not args.csv or not args.rows:
            p.error("--table needs --csv and the methods' CSVs")
        return table(args.rows, args.csv)
    if not (args.method and args.est and args.truth and args.aligned and args.journeys):
        p.error("give --method, --est, --truth, --aligned and --journeys")
    row = score(args)
    line = {k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in row.items()}
    if args.csv:
        new = not os.path.exists(args.csv)
        with open(args.csv, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS)
            if new:
                w.writeheader()
            w.writerow(line)
    else:
        print(",".join(COLUMNS))
        print(",".join(str(line[c]) for c in COLUMNS))


if __name__ == "__main__":
    sys.exit(main())
