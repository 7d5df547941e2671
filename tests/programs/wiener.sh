# rtw-wiener against SciPy (csd / welch, the same regularised H, irfft; the goldens of
# tools/dev/make_golden_wiener.py), the output-channel policy, and bad input.
source "$RTW_SOURCE/tests/programs/lib.sh"
D="$RTW_TEST_DATA/wiener"
for f in train1 train2; do
  check rtw-convert --from csv --rate 100 --units 'm/s^2 m' -i "$D/$f.csv" -o $f.rtw
done
check rtw-convert --from csv --rate 100 --units 'm/s^2' -i "$D/apply.csv" -o apply.rtw

# fit: the response's bins equal SciPy's to 1e-9 of the largest |H| (resp. density).
check rtw-wiener fit --train train1.rtw train2.rtw --input x --target y --segment 1.28 -o r.txt
grep -qx 'segments: 47' r.txt || die "segment count"
grep -qx 'segment: 128' r.txt && grep -qx 'overlap: 64' r.txt || die "segment and overlap"
awk 'NR == FNR { if ($1 != "#") { for (i = 1; i <= 5; i++) g[FNR, i] = $i; n = FNR } ; next }
     body { k++; for (i = 1; i <= 5; i++) r[k + 1, i] = $i }
     /^$/ { body = 1 }
     END {
       if (k != n - 1) { print "bins " k " vs " n - 1; exit 1 }
       for (j = 2; j <= n; j++) for (i = 2; i <= 5; i++) {
         a = g[j, i] < 0 ? -g[j, i] : g[j, i]; if (a > m[i]) m[i] = a }
       m[3] = m[2] = (m[2] > m[3] ? m[2] : m[3])
       for (j = 2; j <= n; j++) for (i = 1; i <= 5; i++) {
         d = r[j, i] - g[j, i]; if (d < 0) d = -d
         if (d > 1e-9 * (i == 1 ? 1 : m[i])) { print "bin " j - 2 " column " i ": " r[j, i] " vs " g[j, i]; exit 1 }
       }
     }' "$D/response.txt" r.txt || die "the response differs from SciPy's"
awk -v want="$(cat "$D/bound.txt")" '/^coherence_bound: / { d = $2 - want; exit !(d < 1e-9 && d > -1e-9) }' r.txt ||
  die "coherence bound"

# apply: the output equals numpy's convolution with fftshift(irfft(H)) to 1e-9 of its peak.
# The goldens are the whole record's values: --no-trust, since rtw-compare scores only the
# samples x_wiener_valid marks valid (tests/programs/trust.sh checks the companions).
check rtw-wiener apply --response r.txt -i apply.rtw -o trusted.rtw
rtw-info trusted.rtw | grep -q 'names: x x_wiener x_wiener_valid x_wiener_sd$' ||
  die "names after apply"
rtw-info trusted.rtw | grep -q 'units: m/s^2 m - m$' ||
  die "the derived channel (and its SD) takes the target's unit"
check rtw-wiener apply --response r.txt --no-trust -i apply.rtw -o out.rtw
rtw-info out.rtw | grep -q 'names: x x_wiener$' || die "names after apply --no-trust"
check rtw-convert --from csv --rate 100 -i "$D/applied.csv" -o want.rtw
json=$(rtw-compare out.rtw want.rtw --channels x_wiener x_wiener --json)
echo "$json" | grep -q '"count": 700,' || die "length after apply"
err=$(echo "$json" | sed 's/.*"max_abs_error": \([^,]*\),.*/\1/')
awk -v e="$err" 'BEGIN { exit !(e < 1e-9 * 2) }' || die "apply differs from SciPy's by $err"
check rtw-wiener apply --response r.txt --replace -i apply.rtw -o rep.rtw
rtw-info rep.rtw | grep -q 'names: x_wiener x_wiener_valid x_wiener_sd$' || die "--replace"
check rtw-wiener apply --response r.txt --name y -i apply.rtw -o named.rtw
rtw-info named.rtw | grep -q 'names: x y y_valid y_sd$' || die "--name"
rtw-wiener apply --response r.txt --channel x -i out.rtw -o - >/dev/null 2>err.txt &&
  die "a second x_wiener was accepted"
grep -q "already" err.txt || die "the clash is not named"

# Bad usage and bad data: one line, the right exit code, no output file.
fails 2 'apply needs --response' rtw-wiener apply -i apply.rtw -o bad.rtw
no_file bad.rtw
fails 2 'fit needs --train' rtw-wiener fit --input x --target y -o bad.txt
no_file bad.txt
fails 2 "unknown command 'fitt'" rtw-wiener fitt --train train1.rtw
fails 2 'apply: --train is for fit' rtw-wiener apply --response r.txt --train train1.rtw -i apply.rtw
fails 1 'train1.rtw: .*no channel' rtw-wiener fit --train train1.rtw train2.rtw --input x --target z -o bad.txt
no_file bad.txt
# Streams shorter than the segment (rtw-wiener(1)): every one shorter, the segment shrinks to
# the longest (train1, 20 s); train2 (12 s) is one zero-padded segment; under half, skipped.
rtw-wiener fit --train train1.rtw train2.rtw --input x --target y --segment 30 -o short.txt 2>warn.txt ||
  die "fit with a 30 s segment: $(cat warn.txt)"
grep -qx "rtw-wiener: warning: every training stream is shorter than the 30 s segment: the segment shrinks to the longest stream's, 20 s (2000 samples), a resolution of 0.05 Hz" warn.txt &&
  grep -qx "rtw-wiener: warning: shorter than the 20 s segment, one zero-padded segment each (its own Hann window): train2.rtw (12 s)" warn.txt &&
  [ "$(wc -l <warn.txt)" = 2 ] || die "short-stream warnings: $(cat warn.txt)"
grep -qx 'segment: 2000' short.txt && grep -qx 'segments: 2' short.txt || die "shrunk segment"
head -n 801 "$D/train2.csv" >cut.csv  # 8 s
check rtw-convert --from csv --rate 100 --units 'm/s^2 m' -i cut.csv -o cut.rtw
rtw-wiener fit --train train1.rtw cut.rtw --input x --target y --segment 19 -o short.txt 2>warn.txt ||
  die "fit with a 19 s segment: $(cat warn.txt)"
grep -qx "rtw-wiener: warning: shorter than half the 19 s segment, skipped: cut.rtw (8 s)" warn.txt ||
  die "skipped warning: $(cat warn.txt)"
grep -qx 'segments: 1' short.txt || die "the skipped stream was counted"
check rtw-convert --from csv --rate 200 --units 'm/s^2' -i "$D/apply.csv" -o fast.rtw
fails 1 'fast.rtw: .*rate 200.* r.txt .*rate 100' rtw-wiener apply --response r.txt -i fast.rtw -o bad.rtw
no_file bad.rtw
check rtw-convert --from csv --rate 100 --units 'm' -i "$D/apply.csv" -o metres.rtw
fails 1 "metres.rtw: channel 'x' is in m" rtw-wiener apply --response r.txt -i metres.rtw -o bad.rtw
sed 's/^segment: 128/segment: 127/' r.txt >odd.txt
fails 1 'odd.txt: .*even' rtw-wiener apply --response odd.txt -i apply.rtw -o bad.rtw
no_file bad.rtw
exit 0
