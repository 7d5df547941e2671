# Short records (a pass over a short surveyed segment, a record cut at a file boundary): pieces of 2.5-4 s go through the pre-processing and the
# estimators with finite output; rtw-wiener fit shrinks its segment to three 2.8 s training
# streams with one warning; a 0.5 s record is refused by rtw-filter and rtw-integrate --method trapezoid with one
# line naming the file, its length and the length needed (one period of the low edge), and no
# output file is left.
source "$RTW_SOURCE/tests/programs/lib.sh"

# piece SECONDS SEED RATE: a CSV of aba (m/s^2, a 3 Hz and a 40 Hz sine plus uniform noise) and
# position (m, 7 m/s) over SECONDS at RATE.
piece() {
  awk -v t="$1" -v seed="$2" -v rate="$3" 'BEGIN {
    srand(seed); print "aba,position"; n = int(t * rate + 0.5)
    for (i = 0; i < n; i++) { s = i / rate
      printf "%.9g,%.9g\n", 2 * sin(6.2831853 * 3 * s) + sin(6.2831853 * 40 * s + 1) + (rand() - 0.5), 7 * s }
  }'
}
# finite FILE CHANNEL: the channel has no non-finite value and is not all zero.
finite() {
  rtw-info --json "$1" | grep -q "\"name\": \"$2\"" || die "$1 has no channel $2"
  rtw-info --json "$1" | tr '{' '\n' | grep "\"name\": \"$2\"" | grep -q '"nonfinite": 0' ||
    die "$1: $2 has non-finite values"
  rtw-info --json "$1" | tr '{' '\n' | grep "\"name\": \"$2\"" | grep -q '"rms": 0[,}]' &&
    die "$1: $2 is all zero"
  return 0
}

# The pre-processing and double integration on 2.5, 3 and 4 s pieces (10 kHz -> 2667 Hz), the
# band's low edge at 1 Hz, the drift high-pass at its default (0.25 Hz: 4 s needed) and at 1 Hz.
for t in 2.5 3 4; do
  piece $t 1 10000 >p$t.csv
  check rtw-convert --from csv --rate 10000 --units 'm/s^2 m' -i p$t.csv -o p$t.rtw
  check rtw-filter --bandpass 1 1000 --channel aba -i p$t.rtw -o f$t.rtw
  check rtw-resample --rate 2667 -i f$t.rtw -o r$t.rtw
  check rtw-integrate --times 2 --highpass 1 --channel aba --name profile -i r$t.rtw -o d$t.rtw
  finite d$t.rtw profile
  # The same as one pipeline.
  rtw-filter --bandpass 1 1000 --channel aba -i p$t.rtw | rtw-resample --rate 2667 |
    rtw-integrate --times 2 --highpass 1 --channel aba --name profile -o pipe$t.rtw ||
    die "the pipeline on the $t s piece failed"
  cmp -s <(rtw-convert --to raw -i d$t.rtw) <(rtw-convert --to raw -i pipe$t.rtw) ||
    die "the pipeline differs from the steps on the $t s piece"
done
check rtw-integrate --times 2 --channel aba --name profile -i r4.rtw -o d4default.rtw
finite d4default.rtw profile
# The spectral integrator (the default) gives a finite estimate of a 3 s piece; its ends are
# marked invalid by profile_valid, not refused.
check rtw-integrate --times 2 --channel aba --name profile -i r3.rtw -o d3default.rtw
finite d3default.rtw profile

# rtw-wiener on pieces: three 2.8 s training streams (x white, y = x[n] + 0.5 x[n-1] + noise,
# 1 kHz) are shorter than the 4 s segment; the fit shrinks it and says so in one line.
for s in 1 2 3 4; do
  awk -v seed=$s 'BEGIN { srand(seed); print "x,y"; p = 0
    for (i = 0; i < 2800; i++) { x = rand() - 0.5; printf "%.9g,%.9g\n", x, x + 0.5 * p + 0.03 * (rand() - 0.5); p = x } }' >w$s.csv
  check rtw-convert --from csv --rate 1000 --units 'm/s^2 m' -i w$s.csv -o w$s.rtw
done
rtw-wiener fit --train w1.rtw w2.rtw w3.rtw --input x --target y -o resp.txt 2>warn.txt ||
  die "fit on three 2.8 s streams failed: $(cat warn.txt)"
[ "$(wc -l <warn.txt)" = 1 ] || die "expected one warning line: $(cat warn.txt)"
grep -qx "rtw-wiener: warning: every training stream is shorter than the 4 s segment: the segment shrinks to the longest stream's, 2.8 s (2800 samples), a resolution of 0.357143 Hz" warn.txt ||
  die "warning text: $(cat warn.txt)"
grep -qx 'segment: 2800' resp.txt && grep -qx 'segments: 3' resp.txt || die "shrunk segment"
awk '/^coherence_bound: / { b = $2 } /^target_rms: / { r = $2 }
     END { exit !(b > 0 && b < 0.1 * r) }' resp.txt || die "coherence bound not finite and small"
# |H| at 100 Hz is |1 + 0.5 e^(-i w)|, w = 2 pi 100 / 1000: 1.4040.
awk 'body && $1 > 99.9 && $1 < 100.5 { m = sqrt($2 * $2 + $3 * $3); d = m - 1.4040; f = 1
       exit !(d < 0.05 && d > -0.05) } /^$/ { body = 1 } END { exit !f }' resp.txt || die "|H| at 100 Hz"
cut -d, -f1 w4.csv | awk 'NR == 1 || NR <= 2501' >a.csv  # 2.5 s
check rtw-convert --from csv --rate 1000 --units 'm/s^2' -i a.csv -o a.rtw
check rtw-wiener apply --response resp.txt --name y -i a.rtw -o est.rtw
finite est.rtw y

# A 0.5 s record cannot carry a 1 Hz low edge: one line, exit 1, no output file.
piece 0.5 2 2667 >half.csv
check rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -i half.csv -o half.rtw
fails 1 'half.rtw: the record, 0.5002 s \(1334 samples\), is shorter than the 1 s \(2667 samples\) it needs: one period of the band.s low edge at 1 Hz' \
  rtw-filter --bandpass 1 1000 -i half.rtw -o bad.rtw
no_file bad.rtw
fails 1 'half.rtw: .*shorter than the 1 s \(2667 samples\) it needs: one period of the drift high-pass \(--highpass\) at 1 Hz' \
  rtw-integrate --times 2 --method trapezoid --highpass 1 --channel aba -i half.rtw -o bad.rtw
no_file bad.rtw
fails 1 'half.rtw: .*one period of the drift high-pass \(--highpass\) at 1 Hz' \
  rtw-integrate --method trapezoid --times 2 --channel aba -i half.rtw -o bad.rtw
no_file bad.rtw
# Streamed from standard input, the error comes at the end of the record: still no file.
fails 1 'stdin: the record' rtw-filter --highpass 1 -o bad.rtw <half.rtw
no_file bad.rtw
# A low-pass has no low edge: the 0.5 s record passes.
check rtw-filter --lowpass 100 -i half.rtw -o lp.rtw
finite lp.rtw aba
exit 0
