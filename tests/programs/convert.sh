# rtw-convert: CSV and raw in and out, bit-exact round trips, clear errors, no half files.
source "$(dirname "$0")/lib.sh"

# f64 values through CSV -> stream -> CSV come back byte for byte (shortest round-trip text).
/usr/bin/python3 - > in.csv <<'PY' || die "python3 failed"
import random, struct
random.seed(3)
print("aba_left,aba_right")
for i in range(2000):
    a = struct.unpack('<d', struct.pack('<Q', random.getrandbits(62)))[0]
    print(f"{repr(random.gauss(0, 5))},{repr(a)}")
PY
check rtw-convert --from csv --rate 20625 --units 'm/s^2 m/s^2' -i in.csv -o s.rtw
check rtw-convert --to csv -i s.rtw -o back.csv
same in.csv back.csv
head -c 5 s.rtw | grep -q '^RTW1' || die "no magic"
grep -a -q '^history: rtw-convert --from csv --rate 20625' s.rtw || die "no history line"

# Pipes work both ways, and raw round trips.
rtw-convert --from csv --rate 20625 < in.csv | rtw-convert --to raw > s.raw || die "pipe"
[ "$(stat -c %s s.raw)" = $((2000 * 16)) ] || die "raw size"
check rtw-convert --from raw --format f64 --channels 2 --rate 20625 -i s.raw -o r.rtw
rtw-convert --to csv -i r.rtw | tail -n +2 > r.csv
tail -n +2 in.csv > in_body.csv
same in_body.csv r.csv
rtw-convert --to raw --format f32 -i s.rtw > s32.raw
[ "$(stat -c %s s32.raw)" = $((2000 * 8)) ] || die "f32 raw size"

# A survey export: axis column in metres, heights in mm.
printf 'dist_on_track,Height_left\n12.000,0.5\n12.002,-0.25\n12.004,1\n' > survey.csv
check rtw-convert --from csv --axis dist_on_track --domain space --scale Height_left=0.001 \
  --rename Height_left=profile_left --units m -i survey.csv -o survey.rtw
rtw-info survey.rtw | grep -q 'rate: 500$' || die "axis rate"
rtw-info survey.rtw | grep -q 'start: 12$' || die "axis start"
rtw-info survey.rtw | grep -q 'names: profile_left$' || die "rename"
[ "$(rtw-convert --to csv -i survey.rtw | sed -n 3p)" = "-0.00025" ] || die "scale"
[ "$(rtw-convert --to csv --axis position -i survey.rtw | sed -n 1p)" = "position,profile_left" ] \
  || die "axis header on output"

# Errors: one line, the file named, exit 1; usage errors exit 2; no output file left behind.
printf 'a,b\n1,2\n3\n' > ragged.csv
fails 1 'ragged.csv: line 3: 1 fields, expected 2' rtw-convert --from csv --rate 1 -i ragged.csv -o out.rtw
no_file out.rtw
printf 'a,b\n1,2\n3,x\n' > text.csv
fails 1 "text.csv: line 3, column b: 'x' is not a number" rtw-convert --from csv --rate 1 -i text.csv -o out.rtw
no_file out.rtw
printf 't,a\n0,1\n1,1\n2.5,1\n3,1\n' > uneven.csv
fails 1 'line 4: axis t = 2.5 deviates from uniform spacing' rtw-convert --from csv --axis t -i uneven.csv -o out.rtw
no_file out.rtw
: > empty.csv
fails 1 'empty.csv: empty input' rtw-convert --from csv --rate 1 -i empty.csv
fails 1 'stdin: not an RTW stream' rtw-convert --to csv < in.csv
fails 1 'cannot open' rtw-convert --to csv -i missing.rtw
fails 2 'needs --rate or --axis' rtw-convert --from csv -i in.csv
fails 2 'give one of --from or --to' rtw-convert
fails 2 "--from must be csv or raw" rtw-convert --from xls --rate 1
fails 2 "unknown option '--bogus'" rtw-convert --bogus
fails 2 "--rate: 'fast' is not a number" rtw-convert --from csv --rate fast
fails 2 'needs --channels' rtw-convert --from raw --format f64 --rate 1 -i s.raw
head -c 17 s.raw > short.raw
fails 1 'short.raw: truncated last frame: 1 bytes left over' rtw-convert --from raw --format f64 --channels 2 --rate 1 -i short.raw -o out.rtw
no_file out.rtw
fails 1 'units for 2 channels' rtw-convert --from csv --rate 1 --units m -i in.csv

# NaN passes through rtw-convert (rtw-info is how one finds it).
printf 'a\n1\nnan\ninf\n' > nan.csv
check rtw-convert --from csv --rate 1 -i nan.csv -o nan.rtw
[ "$(rtw-convert --to csv -i nan.rtw | tr '\n' ' ')" = "a 1 nan inf " ] || die "nan round trip"
echo "convert: ok"
