#!/usr/bin/python3
"""Simulated aligned ABA + profile data for rtw-train, as CSV on stdout.

The profile u(t) is band-limited random noise with an amplitude spectrum ~ 1/f (rail roughness
seen at constant speed) over --band Hz; the ABA is its exact second time derivative (computed
in the frequency domain) passed through a wheelset resonance 1/(1 - (f/f0)^2 + 2j*zeta*f/f0),
so the physics model a = u'' (paper eq. (9)) holds only approximately and the decoder has
something to learn. Pipe into: rtw-convert --from csv --rate 2667 --units 'm/s^2 m'.
"""
import argparse
import sys

import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--seconds", type=float, default=60)
    p.add_argument("--rate", type=float, default=2667)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--band", type=float, nargs=2, default=(10, 400))
    p.add_argument("--f0", type=float, default=90, help="resonance (Hz); 0: a = u'' exactly")
    p.add_argument("--zeta", type=float, default=0.3)
    p.add_argument("--rms", type=float, default=1e-4, help="profile RMS in metres")
    a = p.parse_args()
    n = int(round(a.seconds * a.rate))
    rng = np.random.default_rng(a.seed)
    f = np.fft.rfftfreq(n, 1 / a.rate)
    spec = rng.normal(size=f.size) + 1j * rng.normal(size=f.size)
    inband = (f >= a.band[0]) & (f <= a.band[1])
    spec[~inband] = 0
    spec[inband] /= f[inband]
    u = np.fft.irfft(spec, n)
    scale = a.rms / np.sqrt(np.mean(u**2))
    spec *= scale
    u *= scale
    w = 2 * np.pi * f
    h = np.ones_like(spec)
    if a.f0 > 0:
        r = f / a.f0
        h = 1 / (1 - r**2 + 2j * a.zeta * r)
    acc = np.fft.irfft(-(w**2) * spec * h, n)
    out = sys.stdout
    out.write("aba_right,profile_right\n")
    np.savetxt(out, np.column_stack([acc, u]), delimiter=",", fmt="%.17g")


if __name__ == "__main__":
    main()
