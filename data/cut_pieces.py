#!/usr/bin/python3
"""Cut a stream into pieces of a few seconds within another stream's span (the
study's short records: each test journey's aligned span cut to 3 s pieces, every method run on a piece alone).

  cut_pieces.py --span aligned/03.rtw --seconds 3 --out pieces/03 pre/03.rtw > pieces/03.list

writes pieces/03_0.rtw, pieces/03_1.rtw, ... (the frames of pre/03.rtw inside consecutive
3 s windows of the span, their start the piece's first time, the header otherwise kept, with a
history line) and prints the pieces' names, one a line. --middle prints START:LENGTH of the
span's middle LENGTH seconds instead (the figures' zoom). --fraction F writes one piece, the
first F of the span (the data-efficiency study's part of a journey).
"""
import argparse
import sys

import rtwstream


def span(path):
    h, d = rtwstream.read(path)
    t = rtwstream.axis(h, len(d))
    return float(t[0]), float(t[-1])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--span", required=True)
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--count", type=int,
                   help="exactly this many pieces, spread evenly over the span")
    p.add_argument("--fraction", type=float, help="one piece: the first FRACTION of the span")
    p.add_argument("--out")
    p.add_argument("--middle", type=float, help="print START:LENGTH of the span's middle")
    p.add_argument("stream", nargs="?")
    a = p.parse_args()
    t0, t1 = span(a.span)
    if a.middle:
        print(f"{(t0 + t1 - a.middle) / 2:.3f}:{a.middle:g}")
        return 0
    if not a.stream or not a.out:
        p.error("give the stream to cut and --out")
    h, d = rtwstream.read(a.stream)
    rate = float(rtwstream.get(h, "rate"))
    start = float(rtwstream.get(h, "start", 0) or 0)
    n = int(round(a.seconds * rate))
    first = int(round((t0 - start) * rate))
    last = int(round((t1 - start) * rate))
    k = 0
    lo, hi = max(0, first), min(len(d), last + 1)
    if a.fraction is not None:
        if not 0 < a.fraction <= 1:
            p.error("--fraction must lie in (0, 1]")
        n = int(round(a.fraction * (hi - lo)))
        starts = [lo]
    elif a.count is not None:
        # Exactly COUNT pieces spread evenly over the span (overlapping where it is shorter than
        # COUNT pieces; the whole span, each, where it is shorter than one).
        n = min(n, hi - lo)
        step = (hi - lo - n) / (a.count - 1) if a.count > 1 else 0
        starts = [lo + int(round(k * step)) for k in range(a.count)]
    else:
        starts = list(range(lo, hi - n + 1, n))
    for i in starts:
        header = [(key, value) for key, value in h if key != "start"]
        header.insert(next(j for j, (key, _) in enumerate(header) if key == "rate") + 1,
                      ("start", repr(start + i / rate)))
        name = f"{a.out}_{k}"
        rtwstream.write(name + ".rtw", header, d[i:i + n],
                        history=f"cut_pieces.py --span {a.span} "
                        + (f"--fraction {a.fraction:g}" if a.fraction else f"--seconds {a.seconds:g}")
                        + f" {a.stream}")
        print(name.split("/")[-1])
        k += 1
    if k == 0:
        sys.exit(f"cut_pieces.py: {a.span}: the span is shorter than one {a.seconds:g} s piece")
    return 0


if __name__ == "__main__":
    sys.exit(main())
