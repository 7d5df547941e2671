#!/usr/bin/python3
"""Golden vectors for the quarter-car tests (tests/unit/test_qcar.cpp), from SciPy.

qcar_highpass.csv: the drift suppression of rtw-qcar invert, a zero-phase 2nd-order Butterworth
high-pass, against scipy.signal.filtfilt (odd padding of 3 periods of the cut-off)."""
import numpy as np
import scipy.signal as ss
import sys, os

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "tests", "data")
rng = np.random.default_rng(4)
fs, fc, n = 100.0, 1.0, 1000
t = np.arange(n) / fs
x = 0.3 + 0.05 * t + np.sin(2 * np.pi * 0.2 * t) + 0.5 * np.sin(2 * np.pi * 7 * t) + 0.1 * rng.standard_normal(n)
b, a = ss.butter(2, fc, "high", fs=fs)
y = ss.filtfilt(b, a, x, padtype="odd", padlen=int(np.ceil(3 * fs / fc)))
with open(os.path.join(out, "qcar_highpass.csv"), "w") as f:
    f.write("x,highpass\n")
    for xi, yi in zip(x, y):
        f.write(f"{xi!r},{yi!r}\n")
