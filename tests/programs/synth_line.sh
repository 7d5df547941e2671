# rtw-synth --line: bad options; the layout of a long-journey data set; positions that never
# decrease, a stop, GNSS errors of the documented size; each passage's truth inside its segment;
# the same bytes for any block size and thread count.
source "$(dirname "$0")/lib.sh"

small="--line 0.2 --rate 2000"
fails 2 "--line must be between 0.2 and 1000 km" rtw-synth --out ds --line 0.1
fails 2 "--line must be between" rtw-synth --out ds --line 5000
fails 2 "do not apply to --line" rtw-synth --out ds --line 1 --length 50
fails 2 "do not apply to --line" rtw-synth --out ds --line 1 --journeys 2
fails 2 "--block must be between" rtw-synth --out ds $small --block 10
no_file ds

check rtw-synth --out a $small --seed 3 --threads 2
for f in manifest.csv segments.csv journey_01.rtw reference_01.rtw truth/profile_01.rtw \
         truth/passage_01.rtw truth/passages.csv truth/stations.csv truth/defects.csv \
         truth/journeys.csv truth/parameters.csv; do
  [ -s "a/$f" ] || die "a/$f missing"
done
[ -z "$(ls -d a.tmp.* 2>/dev/null)" ] || die "temporary folder left behind"
grep -qx '01,reference_01.rtw,50,150,100,.*' a/segments.csv || die "segment: $(cat a/segments.csv)"
info=$(rtw-info a/journey_01.rtw)
echo "$info" | grep -q "names: aba_left aba_right position speed" || die "channels: $info"
echo "$info" | grep -q "history: rtw-synth --seed 3 --line 0.2 .* --sensor iepe$" || die "history"
echo "$info" | grep -q "synth_options: line=0.2 " || die "options key"
rtw-info a/reference_01.rtw | grep -q "^  start: 50$" || die "reference start"
rtw-info a/reference_01.rtw | grep -q "frames 50001," || die "reference covers 50..150 m"
rtw-info a/truth/profile_01.rtw | grep -q "^  start: 40$" || die "truth profile start"

PYTHONPATH="$RTW_SOURCE/python" /usr/bin/python3 - <<'PY' || die "the journey's checks failed"
import csv, numpy as np, rtwstream
h, j = rtwstream.read("a/journey_01.rtw")
rate = float(rtwstream.get(h, "rate"))
pos, speed = j[:, 2], j[:, 3]
assert np.all(np.diff(pos) >= 0), "recorded positions decrease"
# A stop of at least 20 s in the middle of the line, and the end at rest.
still = np.flatnonzero(speed == 0)
runs = np.split(still, np.flatnonzero(np.diff(still) > 1) + 1)
long_stops = [r for r in runs if len(r) >= 20 * rate]
assert len(long_stops) >= 1, "no stop"
assert speed.max() > 3, "never moved"
jt = next(csv.DictReader(open("a/truth/journeys.csv")))
assert abs(float(jt["end_position"]) - 200) < 1, jt["end_position"]
# The passage: true positions inside the segment +- 20 m, on the journey's frames.
p = next(csv.DictReader(open("a/truth/passages.csv")))
ht, t = rtwstream.read("a/truth/passage_01.rtw")
first, last = int(p["first_frame"]), int(p["last_frame"])
assert t.shape[0] == last - first + 1
assert abs(float(rtwstream.get(ht, "start")) - first / rate) < 1e-9
assert t[:, 0].min() >= 30 and t[:, 0].max() <= 170 and t[:, 0].max() > 160, (t[:, 0].min(), t[:, 0].max())
assert np.all(np.diff(t[:, 0]) >= 0)
# GNSS error = offset + drift (at most 0.6 m) on those frames, f32 rounding aside.
err = pos[first:last + 1] - t[:, 0]
off = float(jt["gnss_offset"])
assert np.all(np.abs(err - off) <= 2 * 0.6 + 1e-3), (err.min(), err.max(), off)
assert err.std() > 1e-3, "no drift"
PY

# The same bytes for any block size and thread count.
check rtw-synth --out b $small --seed 3 --threads 1 --block 1500
diff -r a b >/dev/null || die "block size or threads changed the data set: $(diff -rq a b)"
exit 0
