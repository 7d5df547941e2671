# rtw-map: three passes of one rail with known GNSS offsets and noise, registered to the first
# and fused: the shifts found, the fused profile nearer the rail than any pass, its SD what its
# error is, the channels and the report; a pass of another rail left out with a warning; bad
# input refused with one line and no output.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the passes failed"
import numpy as np, rtwstream
rng = np.random.default_rng(5)
def rail(seed):
    r = np.random.default_rng(seed)
    lam = 0.05 * 100 ** r.random(60); k = 2 * np.pi / lam; phi = 2 * np.pi * r.random(60)
    return lambda x: (2e-5 * np.sin(np.outer(x, k) + phi)).sum(1)
h = rail(1)
rate, v = 2667.0, 8.0
t = np.arange(int(150 / v * rate)) / rate
x = 20 + v * t
# Every pass's estimate errs by an error they all share (the method's own, 5.5 um RMS) and by
# noise of its own, smooth over a few frames as an estimate's is (unit variance); each says so
# in its profile_sd.
shared = rail(3)(x) / 20
window = np.hanning(17)
def noise():
    n = np.convolve(rng.standard_normal(len(x) + 16), window, "valid")
    return n / np.std(n)
for name, offset, sigma, seed in (("a", 0.0, 1e-5, 1), ("b", 0.21, 2e-5, 1), ("c", -0.13, 1.5e-5, 1), ("other", 0.0, 1e-5, 9)):
    z = (h if seed == 1 else rail(seed))(x) + shared + sigma * noise()
    sd = np.full(len(x), np.sqrt(sigma ** 2 + np.mean(shared ** 2)))
    hdr = rtwstream.make_header(5, "time", rate, channel_names=["profile", "profile_sd", "position", "speed", "aba"], units=["m", "m", "m", "m/s", "m/s^2"])
    hdr.append(("journey", name))
    rtwstream.write(name + ".rtw", hdr, np.column_stack([z, sd, x + offset, np.full(len(x), v), np.zeros(len(x))]))
PY
check rtw-map --weights hat a.rtw b.rtw c.rtw --report map.json -o map.rtw
info=$(rtw-info map.rtw)
echo "$info" | grep -qx '  domain: space' || die "not a space stream: $info"
echo "$info" | grep -qx '  rate: 500' || die "not on the 2 mm grid: $info"
echo "$info" | grep -qx '  names: profile profile_sd profile_valid passes' || die "channels: $info"
echo "$info" | grep -qx '  journey: a' || die "the first pass's keys not kept: $info"
echo "$info" | grep -q '^  history: rtw-map --weights hat a.rtw b.rtw c.rtw' || die "history: $info"
/usr/bin/python3 - <<'PY' || die "the map"
import json, numpy as np, rtwstream
r = json.load(open("map.json"))
p = r["passes"]
assert [q["status"] for q in p] == ["reference", "registered", "registered"], p
# The shift is the pass's position minus the map's (the first pass's).
assert abs(p[1]["shift_m"] - 0.21) < 2e-3 and abs(p[2]["shift_m"] + 0.13) < 2e-3, [q["shift_m"] for q in p]
assert r["bands_m"] == [3, 1, 0.3, 0.1, 0.03] and all(len(q["band_sd_m"]) == 6 for q in p), r
# Every band weighs the quietest pass (a) most.
assert all(p[0]["weight"][b] > max(p[1]["weight"][b], p[2]["weight"][b]) for b in range(6)), p
def rail(seed):  # as above
    r = np.random.default_rng(seed)
    lam = 0.05 * 100 ** r.random(60); k = 2 * np.pi / lam; phi = 2 * np.pi * r.random(60)
    return lambda x: (2e-5 * np.sin(np.outer(x, k) + phi)).sum(1)
h, d = rtwstream.read("map.rtw")
x = rtwstream.axis(h, len(d))
truth = rail(1)(x)
passes = rtwstream.column(h, d, "passes")
inner = (passes == 3) & (x > x[0] + 5) & (x < x[-1] - 5)
assert inner.sum() > 0.8 * len(x), inner.sum()
err = rtwstream.column(h, d, "profile")[inner] - truth[inner]
rms = np.sqrt(np.mean(err ** 2))
# Each pass errs by sqrt(sigma^2 + shared^2): 11.4 um for the best. The map errs by the shared
# error, which no average removes, and the inverse-variance mean of the noises: 9.4 um. Its SD
# says so.
ms = np.mean((rail(3)(x[inner]) / 20) ** 2)
theory = np.sqrt(ms + 1 / sum(1 / s ** 2 for s in (1e-5, 2e-5, 1.5e-5)))
assert rms < 0.9 * np.sqrt(1e-10 + ms) and abs(rms / theory - 1) < 0.1, (rms, theory)
sd = rtwstream.column(h, d, "profile_sd")[inner]
assert 0.85 < np.sqrt(np.mean(sd ** 2)) / rms < 1.15, (np.sqrt(np.mean(sd ** 2)), rms)
assert rtwstream.get(h, "map_sd") == "bands + shared", rtwstream.get(h, "map_sd")
assert np.array_equal(rtwstream.column(h, d, "profile_valid"), (passes > 0).astype(float))
PY
# The default weights are equal: the plain mean of the registered passes.
check rtw-map a.rtw b.rtw c.rtw --report equal.json -o equal.rtw
/usr/bin/python3 -c '
import json; p = json.load(open("equal.json"))["passes"]
assert all(abs(w - 1 / 3) < 1e-12 for q in p for w in q["weight"]), p
' || die "equal weights"
# A pass of another rail does not register: reported, warned of, left out; the map goes on.
rtw-map a.rtw other.rtw b.rtw --report other.json -o other_map.rtw 2> other.err || die "$(cat other.err)"
grep -q "^rtw-map: warning: other.rtw: left out: does not correlate clearly" other.err || die "warning: $(cat other.err)"
/usr/bin/python3 -c '
import json; p = json.load(open("other.json"))["passes"]
assert [q["status"] for q in p] == ["reference", "left out", "registered"], p
assert p[1]["samples"] == 0 and p[1]["weight"] == [], p[1]
' || die "other report"
# --no-register: the positions as they are (b's 0.21 m then blurs the map).
check rtw-map --no-register a.rtw b.rtw --report raw.json -o raw.rtw
grep -q '"mode": "none"' raw.json || die "no-register mode: $(cat raw.json)"
# --compare: the map of a, b, c against that of the same passes with a joint dipping 0.3 mm
# deeper at 80 m (in every pass: a change on the track): one change, at 80 m, its depth.
/usr/bin/python3 - <<'PY' || die "making the later passes failed"
import numpy as np, rtwstream
for name in ("a", "b", "c"):
    h, d = rtwstream.read(name + ".rtw")
    x = rtwstream.column(h, d, "position") - {"a": 0.0, "b": 0.21, "c": -0.13}[name]  # the true x
    u = (x - 80) / 0.6
    d[:, 0] -= np.where(np.abs(u) < 0.5, 3e-4 * 0.5 * (1 + np.cos(2 * np.pi * u)), 0)
    rtwstream.write(name + "_later.rtw", h, d)
PY
check rtw-map a.rtw b.rtw c.rtw -o before.rtw
check rtw-map a_later.rtw b_later.rtw c_later.rtw -o after.rtw
check rtw-map --compare before.rtw after.rtw --difference diff.rtw --report cmp.json -o changes.csv
/usr/bin/python3 - <<'PY' || die "the changes: $(cat changes.csv)"
import csv, json, numpy as np, rtwstream
rows = list(csv.DictReader(open("changes.csv")))
assert list(rows[0]) == ["position", "length", "depth_change", "score", "sd"], rows[0]
assert len(rows) == 1, rows
r = rows[0]
assert abs(float(r["position"]) - 80) < 0.3 and abs(float(r["depth_change"]) - 3e-4) < 0.3 * 3e-4, r
assert float(r["score"]) > 5.5 and float(r["sd"]) > 0, r
h, d = rtwstream.read("diff.rtw")
assert rtwstream.names(h) == ["difference", "difference_sd", "difference_valid"], rtwstream.names(h)
x = rtwstream.axis(h, len(d))
assert np.min(d[np.abs(x - 80) < 0.1, 0]) < -2e-4, "the dip is not in the difference"
c = json.load(open("cmp.json"))
assert c["status"] == "registered" and abs(c["shift_m"]) < 2e-3 and c["changes"] == 1, c
assert len(c["noise_m"]) == 4, c
PY
# ... and a map against itself: no change.
check rtw-map --compare before.rtw before.rtw -o none.csv
[ "$(wc -l < none.csv)" = 1 ] || die "a map differs from itself: $(cat none.csv)"
fails 2 "compare takes two maps" rtw-map --compare before.rtw -o bad.csv
fails 2 "difference needs --compare" rtw-map --difference d.rtw a.rtw -o bad.rtw
no_file bad.csv
# Bad input: one line, the file named, no output.
fails 1 "a.rtw: no channel 'estimate'" rtw-map --channel estimate a.rtw b.rtw -o bad.rtw
no_file bad.rtw
fails 1 "nothere.rtw" rtw-map a.rtw nothere.rtw -o bad.rtw
no_file bad.rtw
fails 2 "bands" rtw-map --bands 0.1 1 a.rtw -o bad.rtw
fails 2 "PASS" rtw-map -o bad.rtw
fails 2 "max-shift" rtw-map --max-shift 0 a.rtw -o bad.rtw
fails 2 "weights must be hat or equal" rtw-map --weights best a.rtw -o bad.rtw
no_file bad.rtw
echo "map: ok"
