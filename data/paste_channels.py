#!/usr/bin/python3
"""Channels of several streams of the same frames side by side in one stream.

Usage: paste_channels.py -o OUT.rtw FILE:CHANNEL[=NAME]...

The study gives the true profile (truth/NN.rtw, at the journey's frames) the recorded position
and speed of the pre-processed journey, so that rtw-indices puts it on the track exactly where
it puts an estimate of the same frames. The streams must have the same rate, domain and number
of frames.
"""
import argparse
import sys

import numpy as np

import rtwstream


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", required=True)
    ap.add_argument("channels", nargs="+", metavar="FILE:CHANNEL[=NAME]")
    args = ap.parse_args()
    cols, names, units, first = [], [], [], None
    for spec in args.channels:
        path, sep, chan = spec.rpartition(":")
        if not sep:
            sys.exit(f"paste_channels.py: {spec}: expected FILE:CHANNEL")
        chan, _, name = chan.partition("=")
        header, data = rtwstream.read(path)
        key = (rtwstream.get(header, "rate"), rtwstream.get(header, "domain"), len(data))
        if first is None:
            first = (header, key, path)
        elif key != first[1]:
            sys.exit(f"paste_channels.py: {path}: rate, domain or frames {key} differ from "
                     f"{first[2]}'s {first[1]}")
        cols.append(rtwstream.column(header, data, chan))
        names.append(name or chan)
        units.append(rtwstream.get(header, "units").split()[rtwstream.names(header).index(chan)])
    header = first[0]
    out = rtwstream.make_header(len(cols), rtwstream.get(header, "domain"),
                                float(rtwstream.get(header, "rate")),
                                start=float(rtwstream.get(header, "start", 0) or 0),
                                channel_names=names, units=units)
    rtwstream.write(args.o, out, np.column_stack(cols),
                    history="paste_channels.py " + " ".join(args.channels))


if __name__ == "__main__":
    main()
