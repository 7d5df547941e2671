#!/usr/bin/python3
"""Golden vectors for rtw-wiener (tests/programs/wiener.sh), computed with SciPy.

Two training pairs (x white-ish, y = a Butterworth band-pass of x plus independent noise) and
one signal to apply the response to, written as CSV; the response scipy.signal.csd / welch give
(Hann, nperseg, noverlap, detrend="constant", density, one-sided), the segment-weighted mean over
the two pairs, H = Sxy / Sxx shrunk by 1 / (1 + (1 - g2) / (2 n g2)) (n: all segments), and the
applied output y[n] = sum_j g[j] x[n + N/2 - j], g = fftshift(irfft(H, N)) times the Hann window,
x extended by odd reflection over N/2 samples at both ends (zeros for an integrating response). Run from the
repository root with Debian's python3-scipy: /usr/bin/python3 tools/dev/make_golden_wiener.py
"""
import os
import numpy as np
import scipy.signal as sig

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "data", "wiener")
RATE, N, OVERLAP = 100.0, 128, 64

rng = np.random.default_rng(13)
sos = sig.butter(2, [5, 20], btype="bandpass", fs=RATE, output="sos")


def pair(n):
    x = rng.standard_normal(n)
    y = sig.sosfilt(sos, x) + 0.3 * rng.standard_normal(n)
    return x, y


def save_csv(name, cols, names):
    with open(os.path.join(OUT, name), "w") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*cols):
            f.write(",".join(repr(float(v)) for v in row) + "\n")


pairs = [pair(2000), pair(1200)]
apply_x = rng.standard_normal(700)
for i, (x, y) in enumerate(pairs):
    save_csv("train%d.csv" % (i + 1), [x, y], ["x", "y"])
save_csv("apply.csv", [apply_x], ["x"])

kw = dict(fs=RATE, window="hann", nperseg=N, noverlap=OVERLAP, detrend="constant",
          scaling="density", return_onesided=True, average="mean")
sxx = syy = sxy = 0
total = 0
for x, y in pairs:
    count = (len(x) - OVERLAP) // (N - OVERLAP)
    f, pxx = sig.welch(x, **kw)
    _, pyy = sig.welch(y, **kw)
    _, pxy = sig.csd(x, y, **kw)
    sxx = sxx + count * pxx
    syy = syy + count * pyy
    sxy = sxy + count * pxy
    total += count
sxx, syy, sxy = sxx / total, syy / total, sxy / total
h = np.zeros_like(sxy)
g2 = np.zeros_like(sxx)
ok = (sxx > 0) & (syy > 0)
g2[ok] = np.minimum(1.0, np.abs(sxy[ok]) ** 2 / (sxx[ok] * syy[ok]))
w = 1.0 / (1.0 + (1.0 - g2[ok]) / (2.0 * total * g2[ok]))
h[ok] = sxy[ok] / sxx[ok] * w
taps = np.fft.fftshift(np.fft.irfft(h, N)) * sig.get_window("hann", N)
# rtw-wiener apply sees zeros outside the signal when the response falls with frequency (its
# mean gain over the lowest tenth of the bins it passes above that over the highest tenth),
# else it extends the signal by odd reflection over N / 2 at both ends (scipy's filtfilt
# padtype "odd") and drops the extension's outputs.
gain = np.abs(h[1:])
gain = gain[gain > 0]
tenth = len(gain) // 10
integrating = len(gain) >= 10 and gain[:tenth].sum() > gain[len(gain) - tenth:].sum()
pad = 0 if integrating else N // 2
ext = apply_x if integrating else np.concatenate(
    (2 * apply_x[0] - apply_x[pad:0:-1], apply_x, 2 * apply_x[-1] - apply_x[-2:-pad - 2:-1]))
full = np.convolve(ext, taps)
applied = full[N // 2 + pad : N // 2 + pad + len(apply_x)]
print("integrating response:", integrating)

with open(os.path.join(OUT, "response.txt"), "w") as o:
    o.write("# frequency re im coherence syy; segments %d\n" % total)
    for k in range(len(f)):
        o.write("%r %r %r %r %r\n" % (f[k], h[k].real, h[k].imag, g2[k], syy[k]))
save_csv("applied.csv", [applied], ["x_wiener"])
bound = np.sqrt(np.sum(syy * (1 - g2)) * RATE / N)
with open(os.path.join(OUT, "bound.txt"), "w") as o:
    o.write("%r\n" % bound)
