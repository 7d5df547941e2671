#!/usr/bin/python3
"""A mutation fuzzer of the workflow's manifest reader (workflow/archive_view.read_manifest).

The reader is Python, so libFuzzer does not apply; this harness plays its part with the same
rules as scripts/fuzz gives the C++ harnesses: every input either reads or is refused with a
ManifestError (one line naming the file), any other exception is a failure, and the process
runs under a 512 MB address-space limit, so a reader that sizes memory from the input fails.

    fuzz_manifest.py SECONDS CORPUS_DIR [SEED]
"""
import os
import random
import resource
import sys
import tempfile
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "workflow"))
import archive_view  # noqa: E402

TOKENS = [b",", b"\n", b"\r\n", b'"', b"\xef\xbb\xbf", b"\x00", b"\xff", b"train", b"Train",
          b"val", b"test", b"path", b"reference", b"split", b"journey", b"segment", b"truth",
          b"truth_profile", b"vehicle", b"../", b"/", b".rtw", b"stream.rtw", b"space.rtw",
          b"RTW1\n", b"x" * 300]


def mutate(rng, data):
    data = bytearray(data)
    for _ in range(rng.randint(1, 6)):
        op = rng.randrange(4)
        at = rng.randint(0, len(data))
        if op == 0 and data:  # delete a run
            del data[at:at + rng.randint(1, 16)]
        elif op == 1:  # insert a token
            data[at:at] = rng.choice(TOKENS)
        elif op == 2 and data:  # flip a byte
            data[min(at, len(data) - 1)] = rng.randrange(256)
        else:  # duplicate a line
            lines = bytes(data).split(b"\n")
            lines.insert(rng.randrange(len(lines) + 1), rng.choice(lines))
            data = bytearray(b"\n".join(lines))
    return bytes(data)


def main():
    seconds, corpus = float(sys.argv[1]), sys.argv[2]
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
    resource.setrlimit(resource.RLIMIT_AS, (512 << 20, 512 << 20))
    seeds = [open(os.path.join(corpus, f), "rb").read() for f in sorted(os.listdir(corpus))]
    work = tempfile.mkdtemp(prefix="fuzz_manifest.")
    # The files the seeds name: a time-domain recording, a space-domain reference.
    with open(os.path.join(work, "stream.rtw"), "wb") as f:
        f.write(b"RTW1\nchannels: 1\nformat: f64\ndomain: time\nrate: 100\n\n" + bytes(8))
    with open(os.path.join(work, "space.rtw"), "wb") as f:
        f.write(b"RTW1\nchannels: 1\nformat: f64\ndomain: space\nrate: 500\n\n" + bytes(8))
    os.chdir(work)
    path, runs, refused, end = os.path.join(work, "m.csv"), 0, 0, time.monotonic() + seconds
    while time.monotonic() < end:
        data = mutate(rng, rng.choice(seeds))
        with open(path, "wb") as f:
            f.write(data)
        try:
            archive_view.read_manifest(path)
        except archive_view.ManifestError as e:
            refused += 1
            if "\n" in str(e) or path not in str(e):
                sys.exit(f"fuzz_manifest: a refusal that is not one line naming the file: {e!r}\n"
                         f"input: {data!r}")
        except Exception as e:  # noqa: BLE001: any other exception is the failure sought
            sys.exit(f"fuzz_manifest: {type(e).__name__}: {e}\ninput: {data!r}")
        runs += 1
    print(f"fuzz_manifest: {runs} inputs, {refused} refused, no failure", file=sys.stderr)


if __name__ == "__main__":
    main()
