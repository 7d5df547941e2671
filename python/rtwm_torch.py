#!/usr/bin/python3
"""The rtw encoder-decoder CNN in PyTorch: .rtwm files (rtwm(5), versions 1 and 2) to and from
PyTorch modules, so that a model trained in PyTorch runs in rtw-cnn and back.

    import rtwm_torch
    model = rtwm_torch.load("data/models/default.rtwm")    # an RtwmModel (torch.nn.Module)
    u = model.encoder(x)                                    # x: (batch, 1, T), normalised ABA
    model = rtwm_torch.build(encoder_linear="1024:512")    # a fresh model to train
    rtwm_torch.export(model, "mine.rtwm")                   # what rtw-cnn --model reads

An RtwmModel has .encoder and .decoder (each a Network: the convolutions and, in version 2, the
linear path) and .header, the file's other keys in order (rate, units, normalisation, loss
weights, information such as best_epoch); export writes them back, so a file loaded and
exported again is byte for byte the same. A model without linear paths is written as version 1,
as rtw-train does. Networks see normalised values, (x - input_mean) / input_std (rtwm(5)).

Command line (exit status 77 when torch cannot be imported: CTest's "skipped"):
  rtwm_torch.py check MODEL... --bin DIR       PyTorch against rtw-cnn --both on a simulated signal
  rtwm_torch.py random -o MODEL [--encoder A]  a PyTorch-initialised model written as .rtwm
  rtwm_torch.py export STATE.pt -o MODEL       a saved state_dict of an RtwmModel written as .rtwm
  rtwm_torch.py bench MODEL --samples N        PyTorch CPU encoder+decoder samples per second

The reader, the writer and numpy_forward() (an independent reference of the forward pass by
rtwm(5)'s sums) need only NumPy.
"""
import argparse
import copy
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field

import numpy as np

try:
    import torch
except Exception:  # ImportError, or a broken installation: the NumPy part still works
    torch = None

SKIP = 77
TOLERANCE = 1e-5  # check: max |rtw-cnn - PyTorch| / max |PyTorch|, per output
DEFAULT_ARCH = "16:9:1,16:9:2,16:9:4,16:9:8,16:9:16,1:9:1"

# The keys the writer places itself (rtwm(5) order); every other key is kept in the header.
_STRUCTURE = ("format", "activation", "encoder", "decoder", "encoder_linear", "decoder_linear",
              "parameters", "checksum")
_BEFORE_ARCH = ("rate",)
_AFTER_ARCH = ("input", "input_unit", "target", "target_unit", "input_mean", "input_std",
               "target_mean", "target_std", "lambda", "beta", "physics")
_KNOWN = _STRUCTURE + _BEFORE_ARCH + _AFTER_ARCH


# --- the file format (NumPy only) ---

def fnv1a64(data, h=0xCBF29CE484222325):
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def parse_arch(text):
    """"C:K:D,..." -> [(channels, kernel, dilation), ...]; one output channel, odd kernels."""
    layers = [tuple(int(v) for v in item.split(":")) for item in text.split(",")]
    if any(len(l) != 3 for l in layers) or layers[-1][0] != 1 or \
            any(k % 2 == 0 or c < 1 or k < 1 or d < 1 for c, k, d in layers):
        raise ValueError(f"bad architecture {text!r} (CHANNELS:KERNEL:DILATION,..., "
                         "odd kernels, the last layer of one channel)")
    return layers


def format_arch(layers):
    return ",".join(f"{c}:{k}:{d}" for c, k, d in layers)


def parse_linear(text):
    """"TAPS:LEAD" -> (taps, lead), "none" -> None."""
    if text == "none":
        return None
    taps, lead = (int(v) for v in text.split(":"))
    if not (1 <= taps <= 10**7 and 0 <= lead < taps):
        raise ValueError(f"bad linear path {text!r} (TAPS:LEAD, 0 <= LEAD < TAPS, or none)")
    return taps, lead


def arch_shapes(arch):
    shapes, cin = [], 1
    for c, k, d in arch:
        shapes.append(((c, cin, k), d))
        cin = c
    return shapes


@dataclass
class Net:
    """One network as arrays: layers [(w (out, in, kernel), b (out,), dilation)] and the
    linear path (g (taps,), bias, lead) or None."""
    layers: list
    linear: tuple = None

    def arch(self):
        return [(w.shape[0], w.shape[2], d) for w, _, d in self.layers]

    def linear_text(self):
        return "none" if self.linear is None else f"{len(self.linear[0])}:{self.linear[2]}"


@dataclass
class Rtwm:
    """A .rtwm file: its activation, two Nets and the other header keys in order."""
    activation: str
    encoder: Net
    decoder: Net
    header: dict = field(default_factory=dict)


def _parse_header(lines, path):
    header = {}
    for n, line in enumerate(lines, start=2):
        key, sep, value = line.partition(": ")
        if not sep or not key:
            raise ValueError(f"{path}: line {n}: expected 'key: value', got {line[:80]!r}")
        if key in header and key in _KNOWN:
            raise ValueError(f"{path}: line {n}: key {key!r} repeated")
        header.setdefault(key, value)  # information keys may repeat: only the first is kept
    return header


def read_rtwm(path):
    """A .rtwm file (version 1 or 2) as an Rtwm; ValueError naming the file if it is damaged."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"\n\n")
    if not data.startswith(b"RTWM") or end < 0:
        raise ValueError(f"{path}: not a .rtwm file (rtwm(5))")
    lines = data[:end].decode("utf-8").split("\n")
    if lines[0] not in ("RTWM1", "RTWM2"):
        raise ValueError(f"{path}: unsupported version {lines[0][4:]!r} (1 and 2 are known)")
    v2 = lines[0] == "RTWM2"
    header = _parse_header(lines[1:], path)
    missing = [k for k in _KNOWN if k not in header and (v2 or not k.endswith("_linear"))]
    if missing:
        raise ValueError(f"{path}: no {missing[0]!r} key")
    if header["format"] != "f32le":
        raise ValueError(f"{path}: unsupported weight format {header['format']!r}")
    if lines[-1] != "checksum: " + header["checksum"]:
        raise ValueError(f"{path}: 'checksum' is not the last header line")
    body = data[end + 2:]
    n = int(header["parameters"])
    if len(body) != 4 * n:
        raise ValueError(f"{path}: {len(body)} weight bytes, {4 * n} expected")
    checksum_at = data.rindex(b"\nchecksum: ", 0, end + 1) + 1
    want = "fnv1a64:%016x" % fnv1a64(body, fnv1a64(data[:checksum_at]))
    if header["checksum"] != want:
        raise ValueError(f"{path}: the header or the weights do not match their checksum")
    values = np.frombuffer(body, dtype="<f4").astype(np.float32)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{path}: non-finite weight")
    pos, nets = 0, []
    for key in ("encoder", "decoder"):
        layers = []
        for shape, d in arch_shapes(parse_arch(header[key])):
            size = int(np.prod(shape))
            w = values[pos:pos + size].reshape(shape)
            b = values[pos + size:pos + size + shape[0]]
            pos += size + shape[0]
            layers.append((w, b, d))
        linear = parse_linear(header[key + "_linear"]) if v2 else None
        if linear is not None:
            taps, lead = linear
            linear = (values[pos:pos + taps], float(values[pos + taps]), lead)
            pos += taps + 1
        nets.append(Net(layers, linear))
    if pos != n:
        raise ValueError(f"{path}: parameters: {n} but the architecture has {pos}")
    other = {k: v for k, v in header.items() if k not in _STRUCTURE}
    return Rtwm(header["activation"], nets[0], nets[1], other)


def default_header(rate=2667.0):
    """The metadata of a fresh model: rtw-cnn's default channel names and units, placeholder
    normalisation and loss weights (set the ones of your training data before export)."""
    return {
        "rate": "%.17g" % rate,
        "input": "aba_right", "input_unit": "m/s^2", "target": "profile_right", "target_unit": "m",
        "input_mean": "0", "input_std": "16", "target_mean": "0", "target_std": "0.0001",
        "lambda": "1", "beta": "0.5", "physics": "on",
    }


def rtwm_bytes(model):
    """An Rtwm as the bytes rtw's writer gives (rtwm(5) key order, version 1 without linear
    paths)."""
    missing = [k for k in _BEFORE_ARCH + _AFTER_ARCH if k not in model.header]
    if missing:
        raise ValueError(f"the header has no {missing[0]!r}")
    weights = bytearray()
    for net in (model.encoder, model.decoder):
        for w, b, _ in net.layers:
            weights += np.asarray(w, dtype="<f4").tobytes() + np.asarray(b, dtype="<f4").tobytes()
        if net.linear is not None:
            g, bias, _ = net.linear
            weights += np.asarray(g, dtype="<f4").tobytes()
            weights += np.asarray([bias], dtype="<f4").tobytes()
    if not np.all(np.isfinite(np.frombuffer(bytes(weights), dtype="<f4"))):
        raise ValueError("non-finite weight: rtw-cnn would refuse the file")
    v2 = model.encoder.linear is not None or model.decoder.linear is not None
    entries = [("format", "f32le"), ("rate", model.header["rate"]),
               ("activation", model.activation),
               ("encoder", format_arch(model.encoder.arch())),
               ("decoder", format_arch(model.decoder.arch()))]
    if v2:
        entries += [("encoder_linear", model.encoder.linear_text()),
                    ("decoder_linear", model.decoder.linear_text())]
    entries += [(k, model.header[k]) for k in _AFTER_ARCH]
    entries += [(k, v) for k, v in model.header.items() if k not in _KNOWN]
    entries.append(("parameters", str(len(weights) // 4)))
    text = "RTWM2\n" if v2 else "RTWM1\n"
    text += "".join(f"{k}: {str(v).replace(chr(10), ' ')}\n" for k, v in entries)
    h = fnv1a64(weights, fnv1a64(text.encode()))
    text += "checksum: fnv1a64:%016x\n\n" % h
    return text.encode() + bytes(weights)


def write_rtwm(path, header, encoder, decoder, activation=None):
    """Writes a .rtwm. encoder, decoder: Nets, or plain layer lists (no linear path); header:
    the keys of default_header() and any information keys (an "activation" there is used)."""
    header = dict(header)
    activation = activation or header.pop("activation", "tanh")
    for k in _STRUCTURE:
        header.pop(k, None)
    nets = [n if isinstance(n, Net) else Net(list(n)) for n in (encoder, decoder)]
    data = rtwm_bytes(Rtwm(activation, nets[0], nets[1], header))
    with open(path, "wb") as f:
        f.write(data)


def numpy_activation(name, z):
    from math import erf
    if name == "tanh":
        return np.tanh(z)
    if name == "relu":
        return np.maximum(z, 0)
    if name == "elu":
        return np.where(z > 0, z, np.expm1(np.minimum(z, 0)))
    if name == "gelu":
        return 0.5 * z * (1 + np.vectorize(erf)(z / np.sqrt(2)))
    raise ValueError(name)


def numpy_forward(layers, x, activation, linear=None):
    """x: (T,) -> (T,), float64, by the definition in rtwm(5) (direct sums, no im2col).
    layers: a Net or its layer list; linear: (g, bias, lead) or None."""
    if isinstance(layers, Net):
        layers, linear = layers.layers, layers.linear
    x = np.asarray(x, dtype=np.float64)
    h = x[None, :]
    for i, (w, b, d) in enumerate(layers):
        cout, cin, k = w.shape
        T = h.shape[1]
        pad = (k - 1) // 2 * d
        hp = np.zeros((cin, T + 2 * pad))
        hp[:, pad:pad + T] = h
        y = np.tile(np.asarray(b, dtype=np.float64)[:, None], (1, T))
        for j in range(k):
            y += np.asarray(w[:, :, j], dtype=np.float64) @ hp[:, j * d:j * d + T]
        h = y if i + 1 == len(layers) else numpy_activation(activation, y)
    out = h[0]
    if linear is not None:
        # y[t] += bias + sum_j g[j] x[t + lead - j]: a full convolution, cut at the lead.
        g, bias, lead = linear
        full = np.convolve(x, np.asarray(g, dtype=np.float64))
        out = out + bias + full[lead:lead + len(x)]
    return out


def decoder_pad(net):
    """The odd extension rtw-cnn gives the decoder's input at each end: its receptive half (the
    stack's or the linear path's reach, whichever is further; one at least, for --both's physics
    ABA; beyond the reach its length changes nothing)."""
    stack = sum((w.shape[2] - 1) // 2 * d for w, _, d in net.layers)
    if net.linear is not None:
        taps, lead = len(net.linear[0]), net.linear[2]
        stack = max(stack, taps - 1 - lead, lead)
    return max(stack, 1)


def odd_extend(x, pad):
    """x extended by 2 x[0] - x[pad..1] before and 2 x[-1] - x[-2..-1-pad] after (scipy's
    filtfilt padtype 'odd'; pad shortened to len(x) - 1), as rtw-cnn extends the decoder's input
    (the encoder's runs zero-padded)."""
    x = np.asarray(x)
    pad = min(pad, len(x) - 1)
    if pad <= 0:
        return x.copy()
    return np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2:-2 - pad:-1]])


# --- PyTorch ---

if torch is not None:
    _ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU,
                    "gelu": torch.nn.GELU}

    class LinearPath(torch.nn.Module):
        """y[t] = bias + sum_j g[j] x[t + lead - j], x zero outside the signal (rtwm(5))."""

        def __init__(self, taps, lead):
            super().__init__()
            if not 0 <= lead < taps:
                raise ValueError(f"a linear path needs 0 <= lead < taps, not {taps}:{lead}")
            self.lead = lead
            self.g = torch.nn.Parameter(torch.zeros(taps))
            self.bias = torch.nn.Parameter(torch.zeros(()))

        def forward(self, x):
            taps = self.g.shape[0]
            # conv1d correlates: the flipped taps, taps - 1 - lead samples of the past padded.
            xp = torch.nn.functional.pad(x, (taps - 1 - self.lead, self.lead))
            return torch.nn.functional.conv1d(xp, self.g.flip(0).view(1, 1, -1)) + self.bias

    class Network(torch.nn.Module):
        """The convolutions of one network (children "0", "1", ..., as an nn.Sequential's),
        the activation after all but the last, and an optional linear path from its input."""

        def __init__(self, arch, activation, linear=None):
            super().__init__()
            if activation not in _ACTIVATIONS:
                raise ValueError(f"activation {activation!r} (tanh, relu, elu or gelu)")
            arch = parse_arch(arch) if isinstance(arch, str) else list(arch)
            self.activation = activation
            cin, i = 1, 0
            for n, (c, k, d) in enumerate(arch):
                self.add_module(str(i), torch.nn.Conv1d(cin, c, k, dilation=d,
                                                        padding=(k - 1) // 2 * d))
                i += 1
                if n + 1 < len(arch):
                    self.add_module(str(i), _ACTIVATIONS[activation]())
                    i += 1
                cin = c
            linear = parse_linear(linear) if isinstance(linear, str) else linear
            self.linear = LinearPath(*linear) if linear else None

        def convs(self):
            return [m for m in self.children() if isinstance(m, torch.nn.Conv1d)]

        def forward(self, x):
            y = x
            for name, m in self.named_children():
                if name != "linear":
                    y = m(y)
            return y if self.linear is None else y + self.linear(x)

    class RtwmModel(torch.nn.Module):
        """The encoder (normalised ABA -> normalised profile) and the decoder (back), with the
        file's other header keys in .header."""

        def __init__(self, encoder, decoder, header=None):
            super().__init__()
            self.encoder, self.decoder = encoder, decoder
            self.header = dict(header if header is not None else default_header())

        def forward(self, x):
            return self.encoder(x)


def torch_or_skip():
    if torch is None:
        print("rtwm_torch.py: torch does not import; skipping", file=sys.stderr)
        sys.exit(SKIP)
    return torch


def _need_torch():
    if torch is None:
        raise ImportError("rtwm_torch: this needs PyTorch (scripts/install-deps --torch)")


def build(encoder=DEFAULT_ARCH, decoder=DEFAULT_ARCH, activation="tanh", encoder_linear=None,
          decoder_linear=None, header=None):
    """A fresh RtwmModel (PyTorch's default initialisation; linear paths "TAPS:LEAD" start at
    zero)."""
    _need_torch()
    return RtwmModel(Network(encoder, activation, encoder_linear),
                     Network(decoder, activation, decoder_linear), header)


def _net_to_torch(net, activation):
    module = Network(net.arch(), activation,
                     None if net.linear is None else (len(net.linear[0]), net.linear[2]))
    with torch.no_grad():
        for conv, (w, b, _) in zip(module.convs(), net.layers):
            conv.weight.copy_(torch.from_numpy(np.array(w)))
            conv.bias.copy_(torch.from_numpy(np.array(b)))
        if net.linear is not None:
            module.linear.g.copy_(torch.from_numpy(np.array(net.linear[0])))
            module.linear.bias.fill_(net.linear[1])
    return module


def _net_from_torch(module):
    convs = module.convs()
    layers = [(c.weight.detach().cpu().numpy(), c.bias.detach().cpu().numpy(), c.dilation[0])
              for c in convs]
    for c in convs:
        if c.padding[0] != (c.kernel_size[0] - 1) // 2 * c.dilation[0] or c.stride[0] != 1:
            raise ValueError("rtw runs stride-1 convolutions with 'same' padding only")
    linear = None
    if module.linear is not None:
        linear = (module.linear.g.detach().cpu().numpy(), float(module.linear.bias),
                  module.linear.lead)
    return Net(layers, linear)


def load(path):
    """A .rtwm file as an RtwmModel (float32, CPU)."""
    _need_torch()
    m = read_rtwm(path)
    return RtwmModel(_net_to_torch(m.encoder, m.activation), _net_to_torch(m.decoder, m.activation),
                     m.header)


def export(model, path):
    """Writes an RtwmModel as the .rtwm rtw-cnn reads (version 2 if it has a linear path)."""
    _need_torch()
    if model.encoder.activation != model.decoder.activation:
        raise ValueError("rtwm(5) has one activation for both networks")
    data = rtwm_bytes(Rtwm(model.encoder.activation, _net_from_torch(model.encoder),
                           _net_from_torch(model.decoder), model.header))
    with open(path, "wb") as f:
        f.write(data)


# --- commands ---

def run(cmd, **kw):
    return subprocess.run(cmd, check=True, **kw)


def simulated_csv(path, seconds, rate, seed):
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    u = sum(1e-3 / f * np.sin(2 * np.pi * f * t + p)
            for f, p in zip(rng.uniform(20, 300, 20), rng.uniform(0, 6.3, 20)))
    a = np.gradient(np.gradient(u, 1 / rate), 1 / rate)
    np.savetxt(path, np.column_stack([a, u]), delimiter=",", header="aba_right,profile_right",
               comments="", fmt="%.17g")


def read_csv(path):
    with open(path) as f:
        names = f.readline().strip().split(",")
    return names, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def cmd_check(args):
    torch_or_skip()
    torch.set_num_threads(1)
    return max(check_one(m, args) for m in args.model)


def check_one(path, args):
    print(f"{path}:")
    model = load(path)
    h = model.header
    mi, si = float(h["input_mean"]), float(h["input_std"])
    mt, st = float(h["target_mean"]), float(h["target_std"])
    with tempfile.TemporaryDirectory() as tmp:
        csv_in = os.path.join(tmp, "in.csv")
        simulated_csv(csv_in, args.seconds, float(h["rate"]), 1)
        rtw_in, rtw_out = os.path.join(tmp, "in.rtw"), os.path.join(tmp, "out.rtw")
        b = args.bin
        run([f"{b}/rtw-convert", "--from", "csv", "--rate", h["rate"], "--units",
             f"{h['input_unit']} {h['target_unit']}", "-i", csv_in, "-o", rtw_in])
        run([f"{b}/rtw-cnn", "--model", path, "--both", "--no-trust", "--channel", "aba_right", "-i",
             rtw_in, "-o", rtw_out])
        csv_out = os.path.join(tmp, "out.csv")
        run([f"{b}/rtw-convert", "--to", "csv", "-i", rtw_out, "-o", csv_out])
        names, got = read_csv(csv_out)
    col = {n: i for i, n in enumerate(names)}
    a = got[:, col["aba_right"]]
    x = torch.from_numpy(((a - mi) / si).astype(np.float32))[None, None, :]
    # Each network on the same input: the decoder on rtw-cnn's profile, so that the encoder's
    # float32 rounding, amplified by the decoder (a differentiator), is not counted twice. The
    # decoder's input odd-extended at both ends (in double, then float32) as rtw-cnn does.
    u_rtw = (got[:, col["profile"]] - mt) / st
    n = len(u_rtw)
    pad = min(decoder_pad(read_rtwm(path).decoder), n - 1)
    u_in = torch.from_numpy(odd_extend(u_rtw, pad).astype(np.float32))[None, None, :]
    with torch.no_grad():
        u = model.encoder(x)
        ad = model.decoder(u_in)[:, :, pad:pad + n]
        # The decoder's own float32 rounding: the same network in float64 on the same input.
        ad64 = copy.deepcopy(model.decoder).double()(u_in.double())[:, :, pad:pad + n]
    ok = True
    # Compared in normalised units, where both are float32 of order 1. The decoder is a
    # differentiator: its output is a small difference of large terms (a second difference's
    # taps), so float32 rounds it to more than 1e-5 of its largest value once no end spike
    # inflates that (the odd extension). Two float32 implementations, each off the exact result
    # by their rounding, differ by up to about twice it: the decoder may differ from PyTorch's by
    # 4 x PyTorch's own float32 rounding (against float64) where that is above 1e-5.
    rounding = {"profile": 0.0, "aba_decoder": float(torch.max(torch.abs(ad.double() - ad64)))}
    for name, ref, mean, std in (("profile", u, mt, st), ("aba_decoder", ad, mi, si)):
        ref = ref[0, 0].double().numpy()
        mine = (got[:, col[name]] - mean) / std
        scale = np.max(np.abs(ref))
        rel = np.max(np.abs(mine - ref)) / scale
        allowed = max(TOLERANCE, 4 * rounding[name] / scale)
        note = f" (its float32 rounding {rounding[name] / scale:.3g})" if rounding[name] else ""
        print(f"  {name}: max |rtw-cnn - PyTorch| / max |PyTorch| = {rel:.3g}, "
              f"allowed {allowed:.3g}{note}")
        ok = ok and rel <= allowed
    return 0 if ok else 1


def cmd_random(args):
    torch_or_skip()
    torch.manual_seed(args.seed)
    model = build(args.encoder, args.decoder, args.activation, args.encoder_linear,
                  args.decoder_linear)
    if args.encoder_linear or args.decoder_linear:
        # Linear paths start at zero for training; random taps make the check see them.
        with torch.no_grad():
            for net in (model.encoder, model.decoder):
                if net.linear is not None:
                    torch.nn.init.normal_(net.linear.g, std=1 / net.linear.g.shape[0] ** 0.5)
                    torch.nn.init.normal_(net.linear.bias, std=0.1)
    export(model, args.output)
    return 0


def cmd_export(args):
    torch_or_skip()
    state = torch.load(args.state, map_location="cpu")
    model = build(args.encoder, args.decoder, args.activation, args.encoder_linear,
                  args.decoder_linear, default_header(args.rate))
    model.load_state_dict(state)
    for kv in args.set or []:
        k, v = kv.split("=", 1)
        model.header[k] = v
    export(model, args.output)
    return 0


def cmd_bench(args):
    import time
    torch_or_skip()
    torch.set_num_threads(args.threads)
    model = load(args.model)
    x = torch.randn(1, 1, args.samples)
    best, best_cpu = float("inf"), float("inf")
    with torch.no_grad():
        model.decoder(model.encoder(x))
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            model.decoder(model.encoder(x))
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
    # Samples per second of wall time and of CPU time (encoder + decoder, best of --repeat).
    print(f"{args.samples / best:.6g} {args.samples / best_cpu:.6g}")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="PyTorch against rtw-cnn --both")
    c.add_argument("model", nargs="+")
    c.add_argument("--bin", required=True, help="directory of rtw-cnn and rtw-convert")
    c.add_argument("--seconds", type=float, default=2)
    for name in ("random", "export"):
        r = sub.add_parser(name, help="a fresh model as .rtwm" if name == "random"
                           else "a saved state_dict as .rtwm")
        if name == "export":
            r.add_argument("state", help="torch.save(model.state_dict()) of an RtwmModel")
            r.add_argument("--rate", type=float, default=2667)
            r.add_argument("--set", action="append",
                           help="KEY=VALUE header entry (statistics, units)")
        else:
            r.add_argument("--seed", type=int, default=1)
        r.add_argument("-o", "--output", required=True)
        r.add_argument("--encoder", default=DEFAULT_ARCH)
        r.add_argument("--decoder", default=DEFAULT_ARCH)
        r.add_argument("--encoder-linear", help="TAPS:LEAD (version 2)")
        r.add_argument("--decoder-linear", help="TAPS:LEAD (version 2)")
        r.add_argument("--activation", default="tanh")
    b = sub.add_parser("bench", help="PyTorch inference speed")
    b.add_argument("model")
    b.add_argument("--samples", type=int, default=1 << 18)
    b.add_argument("--threads", type=int, default=1)
    b.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    try:
        return {"check": cmd_check, "random": cmd_random, "export": cmd_export,
                "bench": cmd_bench}[args.command](args)
    except (ValueError, OSError) as e:
        print(f"rtwm_torch.py: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
