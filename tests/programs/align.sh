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
rtwstream.write("far.rtw", rtwstream.make_header(1, "space", 500, start=5000, channel_names=["profile_left"], units=["m"]), h(xr)[:, None])
PY
check rtw-align --reference ref.rtw --report report.json -i journey.rtw -o aligned.rtw
/usr/bin/python3 -c '
import json; r = json.load(open("report.json"))
assert abs(r["shift_m"] - (-1.2345)) < 1e-3, r
assert r["low_confidence"] is False and r["confidence"] > 1.5 and r["peak"] > 0.5, r
assert r["pairs"][0]["channel"] == "aba_left" and r["pairs"][0]["ref_channel"] == "profile_left", r
' || die "report: $(cat report.json)"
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
