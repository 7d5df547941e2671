#!/usr/bin/python3
"""Read and write RTW streams (rtw-stream(5)) with NumPy.

    import rtwstream
    header, data = rtwstream.read("journey_01.rtw")   # data: frames x channels, float64
    names = rtwstream.names(header)
    t = rtwstream.axis(header, len(data))               # time (or distance) of each frame
    aba = rtwstream.column(header, data, "aba_left")
    rtwstream.write("out.rtw", header, data)           # header: list of (key, value) pairs

The header is kept as an ordered list of (key, value) pairs, so unknown keys and every
`history` line survive a round trip. Samples are little-endian f32 or f64 as `format` says.
"""
import math
import sys

import numpy as np

MAGIC = b"RTW1\n"
MAX_HEADER = 64 * 1024


def _parse_header(text):
    entries = []
    for line in text.split("\n"):
        key, sep, value = line.partition(":")
        if not sep:
            raise ValueError(f"header line {line!r} is not 'key: value'")
        entries.append((key, value.strip(" \t")))
    return entries


def get(header, key, default=None):
    for k, v in header:
        if k == key:
            return v
    return default


def names(header):
    n = int(get(header, "channels"))
    value = get(header, "names")
    return value.split() if value else [f"ch{i}" for i in range(n)]


def axis(header, n):
    """The time (or distance) of each of n frames: start + i / rate."""
    return float(get(header, "start", 0) or 0) + np.arange(n) / float(get(header, "rate"))


def column(header, data, name):
    """The samples of the channel called name (a view into data)."""
    channel_names = names(header)
    if name not in channel_names:
        raise ValueError(f"no channel {name!r} (channels: {' '.join(channel_names)})")
    return data[:, channel_names.index(name)]


def _dtype(header):
    fmt = get(header, "format")
    if fmt not in ("f32", "f64"):
        raise ValueError(f"'format' must be f32 or f64, not {fmt!r}")
    return np.dtype("<f4" if fmt == "f32" else "<f8")


def read(path):
    """Returns (header, data) with data of shape (frames, channels), float64."""
    with open(path, "rb") as f:
        raw = f.read()
    if not raw.startswith(MAGIC):
        raise ValueError(f"{path}: not an RTW stream")
    end = raw.find(b"\n\n", len(MAGIC) - 1)
    if end < 0 or end + 2 > MAX_HEADER:
        raise ValueError(f"{path}: header has no ending empty line within 64 KiB")
    text = raw[len(MAGIC):end].decode("utf-8")
    header = _parse_header(text) if text else []
    channels = int(get(header, "channels"))
    dtype = _dtype(header)
    body = raw[end + 2:]
    frame = channels * dtype.itemsize
    if len(body) % frame:
        raise ValueError(f"{path}: truncated last frame: {len(body) % frame} bytes left over")
    data = np.frombuffer(body, dtype=dtype).reshape(-1, channels).astype(np.float64)
    return header, data


def _number(v):
    """Shortest round-trip text of a float, as the C++ writer prints it."""
    if float(v).is_integer() and abs(v) < 1e16:
        return str(int(v))
    return repr(float(v))


def make_header(channels, domain, rate, fmt="f64", start=None, channel_names=None, units=None):
    header = [("channels", str(channels)), ("format", fmt), ("domain", domain),
              ("rate", _number(rate))]
    if start is not None:
        header.append(("start", _number(start)))
    if channel_names is not None:
        header.append(("names", " ".join(channel_names)))
    if units is not None:
        header.append(("units", " ".join(units)))
    return header


def write(path, header, data, history=None):
    """Writes data (frames x channels) under header; appends a history line if given."""
    header = list(header)
    if history:
        header.append(("history", history))
    data = np.asarray(data, dtype=np.float64)
    if data.ndim == 1:
        data = data[:, None]
    channels = int(get(header, "channels"))
    if data.shape[1] != channels:
        raise ValueError(f"data has {data.shape[1]} channels, header {channels}")
    rate = float(get(header, "rate"))
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError("'rate' must be positive and finite")
    text = "RTW1\n" + "".join(f"{k}: {v}\n" for k, v in header) + "\n"
    with open(path, "wb") as f:
        f.write(text.encode("utf-8"))
        f.write(data.astype(_dtype(header)).tobytes())


if __name__ == "__main__":
    for p in sys.argv[1:]:
        h, d = read(p)
        print(p, dict(h), d.shape)
