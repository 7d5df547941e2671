# rtw-defects: a weld and a squat drawn into the ABA of a steady journey are found where they
# are, in both directions of travel; repeated journeys are fused; marks; bad input.
source "$(dirname "$0")/lib.sh"
# journey.csv: a = v^2 z''(x) of a raised-cosine weld dip (0.4 m, 0.3 mm) at 20 m and a squat
# (3 cm, 0.2 mm) at 30 m, at 5 m/s, 10 kHz, with 0.05 m/s^2 of noise; DIR -1 drives back.
journey() {
  /usr/bin/python3 -c '
import math, random, sys
d = int(sys.argv[1]); random.seed(3)
v, rate, n = 5.0, 10000, 80000
defects = [(20.0, 0.4, 0.3e-3), (30.0, 0.03, 0.2e-3)]
print("aba_left,position,speed")
for i in range(n):
    x = v * i / rate if d > 0 else 40 - v * i / rate
    a = random.gauss(0, 0.05)
    for c, l, depth in defects:
        xi = (x - c) / l
        if abs(xi) < 0.5:
            a += v * v * depth / 2 * (2 * math.pi / l) ** 2 * math.cos(2 * math.pi * xi)
    print(f"{a!r},{x!r},{v!r}")
' "$1" | rtw-convert --from csv --rate 10000 --units 'm/s^2 m m/s'
}
journey 1 > fwd.rtw
journey -1 > back.rtw
rtw-defects < fwd.rtw > one.csv || die "rtw-defects exited $?"
head -1 one.csv | grep -qx 'rail,kind,position,length,depth,wavelength,confidence,journeys,passes,score' || die "header: $(head -1 one.csv)"
[ "$(wc -l < one.csv)" = 3 ] || die "expected two defects: $(cat one.csv)"
# rail,kind,position,length,depth: the weld within 2 cm and 15 % of its depth, the squat within 2 cm.
awk -F, 'NR == 2 && !($1 == "left" && $2 == "weld" && $3 > 19.98 && $3 < 20.02 && $5 > 0.255e-3 && $5 < 0.345e-3) { exit 1 }
         NR == 3 && !($2 == "squat" && $3 > 29.98 && $3 < 30.02) { exit 1 }' one.csv || die "defects: $(cat one.csv)"
check rtw-defects back.rtw -o back.csv
awk -F, 'NR == 2 && !($3 > 19.98 && $3 < 20.02) { exit 1 }' back.csv || die "backward: $(cat back.csv)"
# Two journeys over the same place: one defect each, seen twice, with a higher confidence.
check rtw-defects fwd.rtw back.rtw -o both.csv
[ "$(wc -l < both.csv)" = 3 ] || die "fused: $(cat both.csv)"
awk -F, 'NR > 1 && !($8 == 2 && $9 == 2) { exit 1 }' both.csv || die "journeys/passes: $(cat both.csv)"
c1=$(awk -F, 'NR == 2 { print $7 }' one.csv); c2=$(awk -F, 'NR == 2 { print $7 }' both.csv)
awk -v a="$c1" -v b="$c2" 'BEGIN { exit !(b > a) }' || die "fused confidence $c2 not above $c1"
# The marks: the journey with defect_left, the weld's depth over its 0.4 m.
check rtw-defects fwd.rtw --marks marks.rtw -o /dev/null
rtw-info marks.rtw | grep -q 'names: aba_left position speed defect_left' || die "marks: $(rtw-info marks.rtw)"
rtw-convert --to csv -i marks.rtw | awk -F, 'NR > 1 && $4 > 0.2e-3 { n++ } END { exit !(n > 700 && n < 900) }' || die "marked frames"
# The marks from standard input (its frames kept in a temporary file) as from the file.
rtw-defects --marks marks_stdin.rtw -o /dev/null < fwd.rtw || die "--marks from stdin exited $?"
rtw-convert --to csv -i marks.rtw > marks.csv
rtw-convert --to csv -i marks_stdin.rtw > marks_stdin.csv
same marks.csv marks_stdin.csv
# --whole is gone: the journeys take one route.
fails 2 "whole" rtw-defects --whole fwd.rtw -o out.csv
no_file out.csv
# Bad input: one line, exit 1 for data, 2 for usage, no output file left.
fails 1 "fwd.rtw: no channel 'nope'" rtw-defects fwd.rtw --channel nope -o out.csv
no_file out.csv
fails 1 "fwd.rtw: .*unit 'm/s'" rtw-defects fwd.rtw --channel speed -o out.csv
no_file out.csv
fails 1 "missing.rtw: cannot open" rtw-defects missing.rtw
fails 2 "--marks needs exactly one JOURNEY" rtw-defects fwd.rtw back.rtw --marks m.rtw
no_file m.rtw
fails 2 "threshold must be positive" rtw-defects --threshold 0 fwd.rtw
fails 2 "rail after ':' must be left or right" rtw-defects --channel aba_left:middle fwd.rtw
fails 2 "standard input can be read only once" rtw-defects - -
# A validity companion: a defect whose window touches an invalid sample is dropped (the squat at
# 30 m, frames within 5 cm of it invalid); all valid, the list is the one without the companion.
rtw-convert --to csv -i fwd.rtw | awk -F, 'NR == 1 { print $0 ",aba_left_valid"; next }
  { print $0 "," (($2 >= 29.95 && $2 <= 30.05) ? 0 : 1) }' |
  rtw-convert --from csv --rate 10000 --units 'm/s^2 m m/s -' > fwdv.rtw
check rtw-defects fwdv.rtw -o v.csv
[ "$(wc -l < v.csv)" = 2 ] || die "the squat in the invalid span was reported: $(cat v.csv)"
[ "$(sed -n 2p v.csv)" = "$(sed -n 2p one.csv)" ] || die "the weld changed: $(cat v.csv)"
rtw-convert --to csv -i fwd.rtw | awk -F, 'NR == 1 { print $0 ",aba_left_valid"; next } { print $0 ",1" }' |
  rtw-convert --from csv --rate 10000 --units 'm/s^2 m m/s -' > fwd1.rtw
check rtw-defects fwd1.rtw -o v1.csv
same v1.csv one.csv
echo "defects: ok"
