#!/usr/bin/env python3
"""A long two-axle-box recording of the shape rtw-synth writes (aba_left, aba_right, position,
speed; f64), made fast for memory and throughput measurements (tests/programs/long_memory.sh,
bench/pipeline.sh): one second of signal repeated, the position advancing by the distance of one
second each time. Speed 7 m/s +- 0.5 m/s (a 1 s sine), so the position increases strictly; ABA
of 2, 31 and 173 Hz sines and a fixed pseudo-random second (not a physical journey: the content
does not matter to memory or speed, only its shape and length).

Usage: long_recording.py SECONDS RATE OUT.rtw   (RATE an integer, samples per second)
"""
import array
import math
import random
import sys


def main():
    seconds, rate, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    rnd = random.Random(16)
    t = [i / rate for i in range(rate)]
    noise = [rnd.gauss(0, 0.3) for _ in range(rate)]
    left = [0.5 * math.sin(2 * math.pi * 2 * x) + 2 * math.sin(2 * math.pi * 31 * x) +
            math.sin(2 * math.pi * 173 * x) + n for x, n in zip(t, noise)]
    right = [0.9 * a - 0.2 * n for a, n in zip(left, noise)]
    # position = 7 t + (0.5 / 2 pi) (1 - cos 2 pi t): speed 7 + 0.5 sin 2 pi t > 0
    pos = [7 * x + 0.5 / (2 * math.pi) * (1 - math.cos(2 * math.pi * x)) for x in t]
    speed = [7 + 0.5 * math.sin(2 * math.pi * x) for x in t]
    frame = array.array('d', [0.0]) * (4 * rate)
    frame[0::4] = array.array('d', left)
    frame[1::4] = array.array('d', right)
    frame[3::4] = array.array('d', speed)
    base = array.array('d', pos)
    with open(out, 'wb') as f:
        f.write(b'RTW1\nchannels: 4\nformat: f64\ndomain: time\nrate: %d\n'
                b'names: aba_left aba_right position speed\nunits: m/s^2 m/s^2 m m/s\n\n' % rate)
        for s in range(seconds):
            off = 7.0 * s
            frame[2::4] = array.array('d', [p + off for p in base])
            frame.tofile(f)


if __name__ == '__main__':
    main()
