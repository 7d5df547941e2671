# rtw-resample against SciPy's resample_poly and numpy.interp, and every bad input.
source "$RTW_SOURCE/tests/programs/dsp_lib.sh"

check rtw-resample --rate 500 -i in.rtw -o r.rtw
close prog_resample r.rtw aba 1e-9 500
rtw-info r.rtw | grep -q 'rate: 500$' || die "rate key"
rtw-info r.rtw | grep -q 'start: 0$' || die "start key"
rtw-info r.rtw | grep -q 'units: m/s^2 m' || die "units"

# Time -> space on the 2 mm grid: position becomes the axis.
check rtw-resample --to-space --position position -i in.rtw -o s.rtw
close prog_space s.rtw aba 1e-9 500 space 100
rtw-info s.rtw | grep -q 'domain: space' || die "domain"
rtw-info s.rtw | grep -q 'names: aba$' || die "position channel not dropped"
# Decreasing direction: the same journey driven backwards gives the same grid and values.
rtw-convert --to csv -i in.rtw | awk -F, 'NR == 1 { print; next } { l[NR] = $0 }
  END { for (i = NR; i > 1; i--) print l[i] }' >rev.csv
check rtw-convert --from csv --rate 2667 -i rev.csv -o rev.rtw
check rtw-resample --to-space --position position -i rev.rtw -o srev.rtw
close prog_space srev.rtw aba 1e-9 500 space 100
# And back at the positions of every input frame (the last lies beyond the last grid point).
fails 1 "frame 999 is outside" rtw-resample --to-time --position position --reference in.rtw -i s.rtw
check rtw-resample --to-time --position position --reference in.rtw --fill 0 -i s.rtw -o back.rtw
[ "$(frames back.rtw)" = 1000 ] || die "to-time frames"
rtw-info back.rtw | grep -q 'rate: 2667$' || die "to-time rate"
check rtw-resample --to-space --position position --interp cubic -i in.rtw -o sc.rtw
[ "$(frames sc.rtw)" = 380 ] || die "cubic frames"

# Bad usage.
fails 2 'up or down factor above 100000' rtw-resample --rate 1234.5678 -i in.rtw -o out.rtw
no_file out.rtw
fails 2 'exactly one of' rtw-resample -i in.rtw
fails 2 'exactly one of' rtw-resample --rate 500 --to-space --position position -i in.rtw
fails 2 'need --position' rtw-resample --to-space -i in.rtw
fails 2 '--interp must be' rtw-resample --to-space --position position --interp spline -i in.rtw
fails 2 'needs --reference' rtw-resample --to-time --position position -i s.rtw
# Bad data: exit 1, no half output file.
fails 1 'already in the space domain' rtw-resample --to-space --position aba -i s.rtw -o out.rtw
no_file out.rtw
fails 1 "in.rtw: .*nosuch" rtw-resample --to-space --position nosuch -i in.rtw -o out.rtw
no_file out.rtw
printf 'aba,position\n1,0\n2,0.004\n3,0.004\n4,0.002\n5,0.008\n' >back.csv
check rtw-convert --from csv --rate 100 -i back.csv -o goback.rtw
fails 1 'goback.rtw: position is not monotone: sample 3 ' \
  rtw-resample --to-space --position position -i goback.rtw -o out.rtw
no_file out.rtw
check rtw-resample --to-space --position position --drop-reversals -i goback.rtw -o out.rtw
[ "$(frames out.rtw)" = 5 ] || die "drop-reversals frames"  # 0, 2, 4, 6, 8 mm
rm out.rtw
printf 'aba,position\n1,0\nnan,0.004\n' >nan.csv
check rtw-convert --from csv --rate 100 -i nan.csv -o nan.rtw
fails 1 'nan.rtw' rtw-resample --rate 50 -i nan.rtw -o out.rtw
no_file out.rtw
fails 1 'outside the space-domain stream' \
  rtw-resample --to-time --position position --reference goback.rtw -i s.rtw -o out.rtw
no_file out.rtw
# Trust companions: a validity is carried as 0/1 (never filtered or interpolated in between), an
# SD linearly; the signal is the same as without them, bit for bit.
/usr/bin/python3 -c '
import math
print("aba,aba_valid,aba_sd,position")
for i in range(600):
    v = 0 if 200 <= i < 210 else 1
    print(f"{math.sin(i / 9)!r},{v},{0.01 + 0.001 * (i >= 300)!r},{i * 0.01!r}")
' | rtw-convert --from csv --rate 1000 --units 'm/s^2 - m/s^2 m' > tc.rtw
rtw-convert --to csv -i tc.rtw | cut -d, -f1,4 | rtw-convert --from csv --rate 1000 --units 'm/s^2 m' > tp.rtw
for mode in '--rate 500' '--to-space --position position --spacing 0.004' \
            '--to-space --position position --spacing 0.004 --interp cubic'; do
  check rtw-resample $mode -i tc.rtw -o tco.rtw
  check rtw-resample $mode -i tp.rtw -o tpo.rtw
  rtw-convert --to csv -i tco.rtw > tco.csv
  rtw-convert --to csv -i tpo.rtw > tpo.csv
  [ "$(cut -d, -f1 tco.csv)" = "$(cut -d, -f1 tpo.csv)" ] || die "$mode: the signal changed beside companions"
  /usr/bin/python3 -c '
import csv, sys
rows = list(csv.DictReader(open("tco.csv")))
vals = [float(r["aba_valid"]) for r in rows]
assert set(vals) <= {0.0, 1.0}, sorted(set(vals))
bad = [i for i, v in enumerate(vals) if v == 0]
mode = sys.argv[1]
if "rate" in mode:
    # 1/2, half 20: output j valid iff inputs 2j-20 .. 2j+20 are inside and valid
    want = [j for j in range(300) if 2 * j - 20 < 0 or 2 * j + 20 >= 600 or (2 * j + 20 >= 200 and 2 * j - 20 <= 209)]
else:
    # grid x = 0.004 k, samples every 0.01 m: invalid where a neighbour is one of samples 200..209
    want = [k for k in range(len(vals)) if 1.99 < 0.004 * k < 2.10]
assert bad == want, (mode, bad, want)
sd = [float(r["aba_sd"]) for r in rows]
assert min(sd) >= 0.01 - 1e-9 and max(sd) <= 0.011 + 1e-9, (min(sd), max(sd))
' "$mode" || die "companions with $mode"
done
exit 0
