#!/usr/bin/python3
"""How far rtw-qcar simulate --sensor (the quarter car's exact discretisation, then the sensor's
high-passes on its output samples, dsp::SensorFilter) is from the quarter car and the sensor as
one 6-state system (the two sensor states z_k' = y_{k-1} - w_k z_k appended), solved by
scipy.signal.lsim with the profile linear between samples (exact for that input).

  check_qcar_sensor.py PARAMS PROFILE.csv SIMULATED.csv RATE

PROFILE.csv: one column `profile` (m); SIMULATED.csv: `rtw-convert --to csv` of
`rtw-qcar simulate --params PARAMS --method exact --sensor SENSOR` of it (the column `aba`);
the sensor is rtw-synth's IEPE chain (0.318 and 0.1 Hz). Prints the relative RMS difference."""
import sys

import numpy as np
import scipy.signal as ss

params, profile, simulated, rate = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
p = {}
for line in open(params):
    line = line.split("#")[0].strip()
    if line:
        k, v = line.split(":")
        p[k.strip()] = float(v)
ms, mus, ks, c, kus = p["m_s"], p["m_us"], p["k_s"], p["c"], p["k_us"]
A = np.array([[-c / ms, c / ms, -ks / ms, ks / ms],
              [c / mus, -c / mus, ks / mus, -(ks + kus) / mus], [1, 0, 0, 0], [0, 1, 0, 0]])
B = np.array([[0], [kus / mus], [0], [0]])
C, D = A[1:2, :], B[1:2, :]
w1, w2 = 2 * np.pi / (2 * np.pi * 0.5), 2 * np.pi * 0.1
Aa, Ba = np.zeros((6, 6)), np.zeros((6, 1))
Aa[:4, :4], Ba[:4] = A, B
Aa[4, :4], Aa[4, 4], Ba[4] = C, -w1, D            # z1' = y - w1 z1
Aa[5, :4], Aa[5, 4], Aa[5, 5], Ba[5] = C, -w1, -w2, D  # z2' = y1 - w2 z2, y1 = y - w1 z1
Ca = np.zeros((1, 6))
Ca[0, :4], Ca[0, 4], Ca[0, 5] = C, -w1, -w2
u = np.loadtxt(profile, skiprows=1)
t = np.arange(u.size) / rate
x0 = np.array([0, 0, u[0], u[0], 0, 0])  # at rest in the equilibrium on u[0], the sensor too
_, y, _ = ss.lsim((Aa, Ba, Ca, D), u, t, X0=x0, interp=True)
header = open(simulated).readline().strip().split(",")
got = np.loadtxt(simulated, delimiter=",", skiprows=1)[:, header.index("aba")]
print("relative RMS difference %.3g (max %.3g m/s^2 of RMS %.3g)"
      % (np.sqrt(np.mean((got - y) ** 2)) / np.sqrt(np.mean(y ** 2)), np.max(np.abs(got - y)),
         np.sqrt(np.mean(y ** 2))))
