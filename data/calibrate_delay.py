#!/usr/bin/python3
"""The vehicle's phase delay per frequency, for rtw-align --phase-delay, from calibration journeys.

The ABA's double integral is the rail profile under the axle seen through the vehicle and track:
D(f) = H(f) P(f). rtw-align correlates D with the trolley profile, so the phase of H moves the
correlation peak by v tau(f), where tau(f) = -arg H(f) / (2 pi f) is the phase delay; it depends
on frequency (the sprung mass near 2-3 Hz, the wheel on the track near 20 Hz), so one constant
delay cannot serve every speed. This estimates tau at the given frequencies from journeys whose
true positions are known (calibration runs; on rtw-synth data: the training and validation
journeys, never the test ones): the cross-spectrum of the true profile under the axle (the
truth chain, data/Makefile's truth/NN.rtw) and the pre-processed ABA, summed over journeys and
rails (Welch), averaged over a band about each frequency.

  data/calibrate_delay.py --synth data/work/synth --pre data/work/pre --truth data/work/truth \\
      [--splits train,val] [--frequencies 1,1.5,2,...]

Prints the --phase-delay argument (F:S pairs, Hz and s) on stdout, a table on stderr.
"""
import argparse, csv, os, sys

import numpy as np
from scipy import signal

import rtwstream  # python/ on PYTHONPATH (data/Makefile exports it)

FREQUENCIES = "1,1.5,2,2.5,3,3.5,4,5,6,7,8,10,12,14,16,18,20,22,25,30,35,40,50,60,70"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synth", required=True)
    ap.add_argument("--pre", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--splits", default="train,val")
    ap.add_argument("--frequencies", default=FREQUENCIES)
    a = ap.parse_args()
    freqs = np.array([float(v) for v in a.frequencies.split(",")])
    splits = set(a.splits.split(","))
    with open(os.path.join(a.synth, "manifest.csv")) as f:
        journeys = [r["journey"] for r in csv.DictReader(f) if r["split"] in splits]
    total, fs, f = None, None, None
    for j in journeys:
        h, d = rtwstream.read(os.path.join(a.pre, j + ".rtw"))
        g, e = rtwstream.read(os.path.join(a.truth, j + ".rtw"))
        start, rate = rtwstream.get(h, "start", 0), rtwstream.get(h, "rate")
        if float(start) != float(rtwstream.get(g, "start", 0)) or rate != rtwstream.get(g, "rate"):
            sys.exit("calibrate_delay: %s: the ABA and the truth chain differ in time axis" % j)
        fs = float(rate)
        n = min(len(d), len(e))
        for side in ("left", "right"):
            aba = rtwstream.column(h, d, "aba_" + side)[:n].astype(float)
            profile = rtwstream.column(g, e, "profile_" + side)[:n].astype(float)
            f, pxy = signal.csd(profile, aba, fs=fs, nperseg=8192)
            total = pxy if total is None else total + pxy
    # aba = -(2 pi f)^2 H profile, so arg H = arg(-Pxy).
    cross = -total
    edges = np.sqrt(freqs[:-1] * freqs[1:])
    lo = np.concatenate([[freqs[0] / np.sqrt(freqs[1] / freqs[0])], edges])
    hi = np.concatenate([edges, [freqs[-1] * np.sqrt(freqs[-1] / freqs[-2])]])
    pairs = []
    print("frequency_hz phase_delay_ms bins", file=sys.stderr)
    for fk, l, u in zip(freqs, lo, hi):
        sel = (f >= l) & (f < u)
        # The phase of the band's summed cross-spectrum (its power-weighted mean): tau = -phase / w.
        phase = np.angle(np.sum(cross[sel]))
        tau = -phase / (2 * np.pi * fk)
        print("%g %.3f %d" % (fk, 1e3 * tau, sel.sum()), file=sys.stderr)
        pairs.append("%g:%.5f" % (fk, tau))
    print(",".join(pairs))


if __name__ == "__main__":
    main()
