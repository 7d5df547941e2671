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
assert set(w[0]) >= {"distance_m", "shift_m", "confidence", "accepted", "fitted_m"}, w[0]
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
fails 2 'drift-window must lie in' rtw-align --reference ref.rtw --drift-window 0 -i journey.rtw -o out.rtw
fails 2 'delay must lie in' rtw-align --reference ref.rtw --delay 5 -i journey.rtw -o out.rtw
info=$(rtw-info aligned.rtw)
echo "$info" | grep -qx '  names: aba_left position profile_left' || die "channels: $info"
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
