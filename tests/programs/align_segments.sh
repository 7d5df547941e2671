# rtw-align over recordings that pass three surveyed segments (repeated --reference): each pass
# aligned to its own known shift, a segment beyond the line reported as not passed, every frame
# written (NaN outside the segments), and the peak memory the same at two recording lengths
# (2 and 8 km of line, 3.7 and 14.8 minutes at 9 m/s): the recording streams through.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the recordings failed"
import numpy as np, rtwstream
rng = np.random.default_rng(16)
def rail(seed):
    r = np.random.default_rng(seed)
    lam = 0.1 * 30 ** r.random(25); k = 2 * np.pi / lam; a = 2e-4 * lam; phi = 2 * np.pi * r.random(25)
    def h(x, d=0):
        out = np.zeros_like(x)
        for kk, aa, pp in zip(k, a, phi):   # sine by sine: no frames x sines matrix
            arg = kk * x + pp
            out += aa * (np.sin(arg) if d == 0 else kk * np.cos(arg) if d == 1 else -kk * kk * np.sin(arg))
        return out
    return h
left, right = rail(1), rail(2)
segments = [(300, 380, 1.25), (900, 980, -0.85), (1500, 1580, 2.05)]   # lo, hi, shift (m)
def error(x):   # each segment's shift over it and 60 m around, linear between
    nodes_x, nodes_e = [], []
    for lo, hi, s in segments:
        nodes_x += [lo - 60, hi + 60]; nodes_e += [s, s]
    return np.interp(x, nodes_x, nodes_e)
rate, v = 2667.0, 9.0
for name, length in (("short", 2000), ("long", 8000)):
    t = np.arange(int(length / v * rate)) / rate
    x = v * t + 0.8 / (2 * np.pi / 9) * np.sin(2 * np.pi / 9 * t)
    vel = v + 0.8 * np.cos(2 * np.pi / 9 * t); acc = -0.8 * 2 * np.pi / 9 * np.sin(2 * np.pi / 9 * t)
    aba = [h(x, 2) * vel ** 2 + h(x, 1) * acc + 0.5 * rng.standard_normal(len(t)) for h in (left, right)]
    hdr = rtwstream.make_header(4, "time", rate, fmt="f32", channel_names=["aba_left", "aba_right", "position", "speed"],
                                units=["m/s^2", "m/s^2", "m", "m/s"])
    rtwstream.write(name + ".rtw", hdr, np.column_stack(aba + [x + error(x), vel]))
for i, (lo, hi, s) in enumerate(segments + [(9000, 9080, 0)]):
    xr = lo + np.arange(int((hi - lo) / 0.002)) * 0.002
    rtwstream.write("ref%d.rtw" % i, rtwstream.make_header(2, "space", 500, start=lo, channel_names=["profile_left", "profile_right"],
                    units=["m", "m"]), np.column_stack([left(xr), right(xr)]))
PY
refs="--reference ref0.rtw --reference ref1.rtw --reference ref2.rtw --reference ref3.rtw"
for n in short long; do
  /usr/bin/time -f %M -o $n.rss rtw-align $refs --report $n.json -i $n.rtw -o $n.out.rtw 2> $n.err \
    || die "$n: $(cat $n.err)"
  grep -q "ref3.rtw: the recording does not pass this segment" $n.err || die "$n warning: $(cat $n.err)"
  /usr/bin/python3 - $n <<'PY' || die "$n: the passes"
import json, math, sys, numpy as np, rtwstream
n = sys.argv[1]
r = json.load(open(n + ".json"))
assert r["references"] == 4 and r["passes_aligned"] == 3 and r["references_not_passed"] == 1, r
seg = r["segments"]
assert [s["reference"] for s in seg] == ["ref0.rtw", "ref1.rtw", "ref2.rtw", "ref3.rtw"], seg
assert seg[3]["status"] == "not passed" and "report" not in seg[3], seg[3]
for s, (lo, shift) in zip(seg, ((300, 1.25), (900, -0.85), (1500, 2.05))):
    a = s["report"]
    assert s["status"] == "aligned" and a["mode"] == "drift", s["status"]
    assert abs(a["shift_m"] - shift) < 4e-3 and a["correction_rms_m"] < 2e-3, (lo, a["shift_m"])
    assert abs(a["overlap_start_m"] - (lo + shift)) < 0.5 and abs(a["overlap_end_m"] - (lo + 80 + shift)) < 0.5, a
    # The frames held: the segment, 2 max_shift and 10 s on each side, not the recording.
    assert (s["frame_last"] - s["frame_first"]) / 2667 < (80 + 20) / 8 + 20, s
h, f = rtwstream.read(n + ".out.rtw")
inp = rtwstream.read(n + ".rtw")[1]
assert f.shape == (inp.shape[0], 7), f.shape
assert rtwstream.names(h)[4:] == ["profile_left", "profile_right", "position_recorded"], rtwstream.names(h)
assert rtwstream.get(h, "align_position") == "corrected"
finite = np.isfinite(f[:, 4])
assert np.array_equal(f[:, [0, 1, 3]], inp[:, [0, 1, 3]]) and np.array_equal(finite, np.isfinite(f[:, 5])), "pass-through"
assert np.array_equal(f[:, 6], inp[:, 2]), "the recorded position"
kept = sum(int(np.sum(finite[s["frame_first"]:s["frame_last"] + 1])) for s in seg[:3])
assert kept == int(finite.sum()) and kept > 3 * 0.9 * 80 / 9 * 2667, kept
# The corrected position: the recorded one less each pass's shift over its kept span, the
# recorded one away from every pass, and no step larger than the recorded ones nearby.
held = np.zeros(len(f), bool)
for s, (lo, shift) in zip(seg, ((300, 1.25), (900, -0.85), (1500, 2.05))):
    held[s["frame_first"]:s["frame_last"] + 1] = True
    span = np.flatnonzero(finite[s["frame_first"]:s["frame_last"] + 1]) + s["frame_first"]
    assert np.max(np.abs(f[span, 6] - f[span, 2] - shift)) < 1e-2, (lo, shift)
assert np.array_equal(f[~held, 2], inp[~held, 2]), "the position away from the passes"
steps, recorded_steps = np.diff(f[:, 2]), np.diff(inp[:, 2])
ulp = float(np.spacing(np.float32(np.max(np.abs(inp[:, 2])))))  # the stream is f32
assert np.max(np.abs(steps - recorded_steps)) < 2.1 / (10 * 2667) + 2 * ulp, np.max(np.abs(steps - recorded_steps))
PY
done
short=$(cat short.rss) long=$(cat long.rss)
/usr/bin/python3 -c "import sys; s, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.2 * s else 1)" "$short" "$long" \
  || die "peak memory grows with the recording: $short kB for 2 km, $long kB for 8 km"
echo "peak RSS: $short kB (2 km), $long kB (8 km)"
# Several references must add the same channels.
/usr/bin/python3 -c '
import numpy as np, rtwstream
rtwstream.write("odd.rtw", rtwstream.make_header(1, "space", 500, start=2000, channel_names=["height"], units=["m"]), np.zeros((1000, 1)) + np.arange(1000)[:, None] * 1e-6)'
fails 1 'odd.rtw: adds other channels than ref0.rtw' rtw-align --reference ref0.rtw --reference odd.rtw -i short.rtw -o x.rtw
no_file x.rtw
