#!/usr/bin/python3
"""Golden input for tests/programs/integrate_sensor.sh: an acceleration recorded through the IEPE
chain of rtw-synth (two analog first-order high-passes, 0.318 and 0.1 Hz), from SciPy.

The true displacement is a sum of sines (sensor_sines.txt: frequency Hz, amplitude m, phase rad),
its acceleration the exact second derivative. The recorded acceleration is that through
H(s) = s / (s + w1) * s / (s + w2), from rest at t = 0, by scipy.signal.lsim at 40 times the
stream's rate (the input linear between those samples: a relative error below 1e-4 at 8 Hz),
kept every 40th sample: sensor_in.f32 (one channel, 100 Hz, 100 s). The test integrates it twice
with --sensor sensor.txt and compares with the sum of sines, which it computes itself."""
import os
import sys

import numpy as np
import scipy.signal as ss

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(__file__), "..", "..", "tests", "data", "dsp")
rate, seconds, fine = 100.0, 100.0, 40
f1, f2 = 1 / (2 * np.pi * 0.5), 0.1  # the sensor's RC of 0.5 s, the acquisition's coupling
rng = np.random.default_rng(31)
freqs = np.array([1.0, 1.3, 1.7, 2.2, 3.1, 4.6, 6.5, 8.0])
amps = 1e-3 / freqs  # m: a rail profile's amplitude falls with frequency
phases = rng.uniform(0, 2 * np.pi, freqs.size)

t = np.arange(int(seconds * rate * fine)) / (rate * fine)
w = 2 * np.pi * freqs
acc = -(amps * w**2 * np.sin(np.outer(t, w) + phases)).sum(axis=1)
w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
num = [1.0, 0.0, 0.0]
den = np.polymul([1.0, w1], [1.0, w2])
_, rec, _ = ss.lsim((num, den), acc, t)
rec = rec[::fine]

rec.astype("<f4").tofile(os.path.join(out, "sensor_in.f32"))
with open(os.path.join(out, "sensor_sines.txt"), "w") as f:
    for fr, a, p in zip(freqs, amps, phases):
        f.write(f"{fr!r} {a!r} {p!r}\n")
with open(os.path.join(out, "sensor.txt"), "w") as f:
    f.write("# the IEPE chain of rtw-synth(1): sensor RC 0.5 s, acquisition coupling 0.1 Hz\n")
    f.write(f"highpass: {f1!r} {f2!r}\n")
