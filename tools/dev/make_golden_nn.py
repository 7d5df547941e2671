#!/usr/bin/python3
"""Golden vectors of the CNN forward pass for tests/unit/test_nn.cpp, from NumPy only.

For each activation, a small encoder-decoder with random weights is written as
tests/data/nn_golden_<act>.rtwm, and nn_golden_<act>.csv holds, per sample, the input ABA
and the encoder and decoder outputs computed by direct sums of rtwm(5)'s definition in float64
(rtwm_torch.numpy_forward), independent of rtw's im2col code. Run from the repository root.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import rtwm_torch as R  # noqa: E402

ENC, DEC = "5:5:1,4:3:3,1:5:2", "3:3:2,1:3:1"


def main():
    out = os.path.join("tests", "data")
    for i, act in enumerate(("tanh", "relu", "elu", "gelu")):
        rng = np.random.default_rng(100 + i)
        nets = []
        for arch in (ENC, DEC):
            layers = []
            for shape, d in R.arch_shapes(R.parse_arch(arch)):
                w = rng.uniform(-0.5, 0.5, shape).astype(np.float32)
                b = rng.uniform(-0.5, 0.5, shape[0]).astype(np.float32)
                layers.append((w, b, d))
            nets.append(layers)
        header = R.default_header()
        header.update({"input_mean": "0.25", "input_std": "2", "target_mean": "-0.001",
                       "target_std": "0.003"})
        R.write_rtwm(os.path.join(out, f"nn_golden_{act}.rtwm"), header, nets[0], nets[1], act)
        n = 600
        t = np.arange(n)
        a = 0.25 + 2 * (np.sin(0.05 * t) + 0.5 * np.sin(0.31 * t + 1) + 0.3 * rng.normal(size=n))
        x = ((a - 0.25) / 2).astype(np.float32).astype(np.float64)  # what rtw-cnn feeds in
        u = R.numpy_forward(nets[0], x, act)
        # The decoder sees the encoder's float32 output.
        ad = R.numpy_forward(nets[1], u.astype(np.float32).astype(np.float64), act)
        np.savetxt(os.path.join(out, f"nn_golden_{act}.csv"),
                   np.column_stack([a, u * 0.003 - 0.001, ad * 2 + 0.25]), delimiter=",",
                   header="aba_right,profile,aba_decoder", comments="", fmt="%.17g")


if __name__ == "__main__":
    main()
