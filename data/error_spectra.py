#!/usr/bin/python3
"""The study's error spectra (results/error_spectra.csv, for rtw-plot --xy --log-x): per profile
method, the power spectral density of its error against the aligned trolley profile on the
aligned span, pooled over the test journeys (Welch: scipy.signal.welch, Hann, 4 s segments,
half overlap, each journey weighted by its segments); and that of the trolley profile itself
(the error of an estimate of zero). In dB re 1 mm^2/Hz, 0.5-1000 Hz.

  error_spectra.py --manifest synth/manifest.csv --est demo/est --aligned aligned \
      --methods "dint qcar ..." -o results/error_spectra.csv
"""
import argparse, csv, os, sys

import numpy as np
import scipy.signal as sig

import rtwstream  # python/ on PYTHONPATH (data/Makefile exports it)

SEGMENT_S = 4.0


def channel(path, name):
    h, d = rtwstream.read(path)
    names = rtwstream.names(h)
    if name not in names:
        sys.exit(f"error_spectra: error: {path}: no channel '{name}'")
    return float(rtwstream.get(h, "start", 0) or 0), float(rtwstream.get(h, "rate")), d[:, names.index(name)]


def on_span(est_path, ref_path):
    """The estimate's samples on the reference's span (mm), and the reference's."""
    s0, rate, est = channel(est_path, "profile")
    r0, rr, ref = channel(ref_path, "profile_left")
    if rr != rate:
        sys.exit(f"error_spectra: error: {est_path}: rate {rate} differs from {ref_path}'s {rr}")
    off = int(round((r0 - s0) * rate))
    n = min(len(ref), len(est) - off)
    if off < 0 or n <= 0:
        sys.exit(f"error_spectra: error: {est_path} does not cover {ref_path}'s span")
    return rate, 1e3 * est[off:off + n], 1e3 * ref[:n]


def pooled_psd(signals, rate):
    n = int(SEGMENT_S * rate)
    total, weight = 0, 0
    for x in signals:
        count = max(1, (len(x) - n // 2) // (n - n // 2))
        f, p = sig.welch(x, fs=rate, window="hann", nperseg=min(n, len(x)), noverlap=None,
                         detrend="constant")
        if len(f) != n // 2 + 1:
            sys.exit("error_spectra: error: a journey's aligned span is shorter than 4 s")
        total, weight = total + count * p, weight + count
    return f, total / weight


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--est", required=True)
    ap.add_argument("--aligned", required=True)
    ap.add_argument("--methods", required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    with open(a.manifest) as f:
        test = [r["journey"] for r in csv.DictReader(f) if r["split"] == "test"]
    columns, freq = {}, None
    for m in a.methods.split():
        errors, refs = [], []
        for j in test:
            rate, est, ref = on_span(os.path.join(a.est, m, j + ".rtw"), os.path.join(a.aligned, j + ".rtw"))
            errors.append(est - ref)
            refs.append(ref)
        freq, columns[m] = pooled_psd(errors, rate)
        if "trolley" not in columns:
            columns["trolley"] = pooled_psd(refs, rate)[1]
    keep = (freq >= 0.5) & (freq <= 1000)
    tmp = a.output + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frequency"] + list(columns))
        for k in np.nonzero(keep)[0]:
            w.writerow([f"{freq[k]:.6g}"] + [f"{10 * np.log10(max(columns[c][k], 1e-30)):.4f}" for c in columns])
    os.replace(tmp, a.output)


if __name__ == "__main__":
    main()
