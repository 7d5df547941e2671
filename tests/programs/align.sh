# rtw-align: recovers a known shift end to end, writes the report, and refuses bad input cleanly.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the journey failed"
import numpy as np, rtwstream
rng = np.random.default_rng(4)
lam = 0.1 * 30 ** rng.random(25); k = 2 * np.pi / lam; a = 2e-4 * lam; phi = 2 * np.pi * rng.random(25)
def h(x, d=0):
    arg = np.outer(x, k) + phi
    return (a * (np.sin(arg) if d == 0 else k * np.cos(arg) if d == 1 else -k * k * np.sin(arg))).sum(1)
rate, v = 2667.0, 4.0
t = np.arange(int(40 / v * rate)) / rate
x = 100 - v * t                       # decreasing direction
aba = h(x, 2) * v * v
shift = -1.2345
hdr = rtwstream.make_header(2, "time", rate, channel_names=["aba_left", "position"], units=["m/s^2", "m"])
hdr.append(("vehicle", "shunter"))
rtwstream.write("journey.rtw", hdr, np.column_stack([aba, x + shift]))
xr = 20 + np.arange(int(150 / 0.002)) * 0.002
rtwstream.write("ref.rtw", rtwstream.make_header(1, "space", 500, start=20, channel_names=["profile_left"], units=["m"]), h(xr)[:, None])
rtwstream.write("flat.rtw", rtwstream.make_header(1, "space", 500, start=20, channel_names=["profile_left"], units=["m"]), np.zeros((len(xr), 1)))
rtwstream.write("timeref.rtw", rtwstream.make_header(1, "time", 500, start=20, channel_names=["profile_left"], units=["m"]), h(xr)[:, None])
pos = x + shift
for name, off in (("glitch5.rtw", 1e5), ("glitch3.rtw", 1e3)):
    p = pos.copy(); p[len(p) // 3] += off
    rtwstream.write(name, hdr, np.column_stack([aba, p]))
rtwstream.write("far.rtw", rtwstream.make_header(1, "space", 500, start=5000, channel_names=["profile_left"], units=["m"]), h(xr)[:, None])
PY
check rtw-align --reference ref.rtw --report report.json -i journey.rtw -o aligned.rtw
/usr/bin/python3 -c '
import json; r = json.load(open("report.json"))
assert abs(r["shift_m"] - (-1.2345)) < 1e-3, r
assert r["low_confidence"] is False and r["confidence"] > 1.5 and r["peak"] > 0.5, r
assert r["pairs"][0]["channel"] == "aba_left" and r["pairs"][0]["ref_channel"] == "profile_left", r
assert r["mode"] == "drift" and r["drift"]["resolved"] is True and r["correction_rms_m"] < 2e-3, r["mode"]
w = r["drift"]["windows"]
assert len(w) > 20 and r["windows"] == len(w) and all(abs(x["fitted_m"] - (-1.2345)) < 3e-3 for x in w), w[:3]
assert set(w[0]) >= {"distance_m", "shift_m", "peak", "confidence", "accepted", "reason", "fitted_m"}, w[0]
assert r["windows_rejected"] == sum(not x["accepted"] for x in w), r["windows_rejected"]
assert 0 <= r["correction_p2p_m"] < 5e-3 and r["correction_p2p_m"] >= r["correction_rms_m"], r
c = r["drift"]["curve"]
assert c["spacing_m"] > 0 and len(c["values_m"]) > 10 and all(abs(v - (-1.2345)) < 3e-3 for v in c["values_m"]), c
' || die "report: $(cat report.json)"
rtw-info aligned.rtw | grep -qx '  align_mode: drift' || die "align_mode key"
rtw-info aligned.rtw | grep -q '^  align_correction_rms: ' || die "align_correction_rms key"
check rtw-align --rigid --reference ref.rtw --report rigid.json -i journey.rtw -o rigid.rtw
grep -q '"mode": "rigid"' rigid.json || die "rigid report: $(cat rigid.json)"
rtw-info rigid.rtw | grep -qx '  align_mode: rigid' || die "rigid align_mode"
# One position sample off by 1e5 m or 1e3 m: bridged, counted, the shift right, quickly and in
# little memory (it once took 9.8 GB, or dropped a third of the frames for a wrong shift).
# (Under AddressSanitizer, whose shadow memory reserves terabytes of address space, only the
# time is bounded.)
vmem=1500000
[ -n "${ASAN_OPTIONS:-}" ] && vmem=unlimited
for g in glitch5 glitch3; do
  ( ulimit -v $vmem; timeout 30 rtw-align --reference ref.rtw --report $g.json -i $g.rtw -o $g.out.rtw 2> $g.err ) \
    || die "$g: $(cat $g.err)"
  grep -q "1 position glitches bridged, the first at sample" $g.err || die "$g warning: $(cat $g.err)"
  /usr/bin/python3 -c '
import json, sys; r = json.load(open(sys.argv[1]))
assert r["position_glitches"] == 1 and abs(r["shift_m"] - (-1.2345)) < 1e-3, r["shift_m"]
assert r["low_confidence"] is False and r["frames_reversed"] == 0, r
' $g.json || die "$g report"
done
# A journey too short for the drift windows: the rigid shift, with a warning on stderr, in the
# report and in the header, never a silent curve.
rtw-align --reference ref.rtw --drift-window 38 --report short.json -i journey.rtw -o short.rtw 2> short.err \
  || die "short journey: $(cat short.err)"
grep -q "^rtw-align: warning: .*drift not resolved (the journey is too short for 4 windows of 38 m); the rigid shift of -1.23" short.err \
  || die "fallback warning: $(cat short.err)"
/usr/bin/python3 -c '
import json; r = json.load(open("short.json"))
assert r["mode"] == "rigid" and r["drift"]["resolved"] is False and "drift not resolved" in r["warnings"][0], r
assert abs(r["shift_m"] - (-1.2345)) < 1e-3, r["shift_m"]
' || die "fallback report: $(head -c 600 short.json)"
rtw-info short.rtw | grep -qx '  align_mode: rigid' || die "fallback align_mode"
fails 2 'drift-window must lie in' rtw-align --reference ref.rtw --drift-window 0 -i journey.rtw -o out.rtw
fails 2 'delay must lie in' rtw-align --reference ref.rtw --delay 5 -i journey.rtw -o out.rtw
# The vehicle calibration: given back in the report; the rail has no lag, so a phase delay of
# 10 ms at 4 m/s moves the shift by 40 mm: the advanced ABA shows the rail 40 mm further along
# (lower positions in this decreasing journey), so reported minus reference grows by 40 mm.
check rtw-align --reference ref.rtw --phase-delay 2:0.01,50:0.01 --sleepers 0.6 --report pd.json -i journey.rtw -o pd.rtw
/usr/bin/python3 -c '
import json; r = json.load(open("pd.json"))
assert r["phase_delay"] == [{"frequency_hz": 2, "delay_s": 0.01}, {"frequency_hz": 50, "delay_s": 0.01}], r["phase_delay"]
assert r["sleeper_spacing_m"] == 0.6 and r["mode"] == "drift", r
assert abs(r["shift_m"] - (-1.2345 + 0.04)) < 3e-3, r["shift_m"]
' || die "phase-delay report: $(head -c 600 pd.json)"
fails 2 'not both' rtw-align --reference ref.rtw --delay 0.01 --phase-delay 2:0.01 -i journey.rtw -o out.rtw
fails 2 'frequencies must be positive and increasing' rtw-align --reference ref.rtw --phase-delay 5:0.01,2:0.01 -i journey.rtw -o out.rtw
fails 2 'F:S pairs' rtw-align --reference ref.rtw --phase-delay 0.01 -i journey.rtw -o out.rtw
fails 2 'sleepers must lie in' rtw-align --reference ref.rtw --sleepers -1 -i journey.rtw -o out.rtw
no_file out.rtw
info=$(rtw-info aligned.rtw)
echo "$info" | grep -qx '  names: aba_left position profile_left position_recorded' || die "channels: $info"
echo "$info" | grep -qx '  align_position: corrected' || die "align_position key: $info"
# The position written is the recorded one corrected by the shift found (reported minus true).
/usr/bin/python3 -c '
import numpy as np, rtwstream
h, d = rtwstream.read("aligned.rtw")
x, raw = rtwstream.column(h, d, "position"), rtwstream.column(h, d, "position_recorded")
assert np.max(np.abs(raw - x - (-1.2345))) < 3e-3, np.max(np.abs(raw - x + 1.2345))
' || die "corrected position"
# ... so that a program mapping onto the track puts the aligned profile where the rail has it.
check rtw-resample --to-space --position position -i aligned.rtw -o aligned_space.rtw
/usr/bin/python3 - <<'PY' || die "the aligned profile in space is not at the rail's positions"
import numpy as np, rtwstream
rng = np.random.default_rng(4)  # the rail of the journey above
lam = 0.1 * 30 ** rng.random(25); k = 2 * np.pi / lam; a = 2e-4 * lam; phi = 2 * np.pi * rng.random(25)
h = lambda x: (a * np.sin(np.outer(x, k) + phi)).sum(1)
hd, d = rtwstream.read("aligned_space.rtw")
x = rtwstream.axis(hd, len(d))
z = rtwstream.column(hd, d, "profile_left")
corr = lambda u, v: float(np.corrcoef(u, v)[0, 1])
assert corr(z, h(x)) > 0.95, corr(z, h(x))
assert corr(z, h(x + 1.2345)) < 0.5, corr(z, h(x + 1.2345))  # where the recorded position puts it
PY
echo "$info" | grep -qx '  vehicle: shunter' || die "unknown key lost"
echo "$info" | grep -q '^  history: rtw-align --reference ref.rtw' || die "history"
echo "$info" | grep -q '^  align_shift: -1.234' || die "align_shift key"
# Bad input: clear errors, no half output, no report.
fails 1 'flat over the journey' rtw-align --reference flat.rtw -i journey.rtw -o out.rtw --report r.json
no_file out.rtw; no_file r.json
fails 1 'timeref.rtw: the reference must be in the space domain' rtw-align --reference timeref.rtw -i journey.rtw -o out.rtw
fails 1 'does not overlap' rtw-align --reference far.rtw -i journey.rtw -o out.rtw
fails 1 '--max-shift limit of 0.5 m' rtw-align --reference ref.rtw --max-shift 0.5 -i journey.rtw -o out.rtw
fails 1 "journey.rtw: no channel 'odometer'" rtw-align --reference ref.rtw --position odometer -i journey.rtw -o out.rtw
fails 1 'ref.rtw: the ABA stream must be in the time domain' rtw-align --reference ref.rtw -i ref.rtw -o out.rtw
fails 2 '--reference REF is required' rtw-align -i journey.rtw
no_file out.rtw
echo "align: ok"
