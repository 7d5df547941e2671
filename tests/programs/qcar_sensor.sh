# rtw-qcar --sensor: simulate records the ABA through the accelerometer chain, invert undoes it
# (the exact inverse of the same discretisation) before the inverse quarter car, so the round
# trip recovers a 1.2 Hz profile that the chain's phase lead (20 degrees there) spoils without it;
# a bad sensor file is named on one line. (fit --sensor: tests/unit/test_qcar_fit.cpp.)
. "$(dirname "$0")/lib.sh"

rtw-qcar params --example > p.txt || die "params --example failed"
printf '# the IEPE chain of rtw-synth\nhighpass: 0.3183098861837907 0.1\n' > sensor.txt
# 1.2 and 7 Hz, 40 s at 2667 Hz.
awk 'BEGIN { print "profile"; pi = 3.141592653589793;
  for (i = 0; i < 106680; i++) { t = i / 2667;
    printf "%.17g\n", 1e-3*sin(2*pi*1.2*t) + 1e-4*sin(2*pi*7*t+0.5) } }' > u.csv
check rtw-convert --from csv --rate 2667 --units m -i u.csv -o u.rtw
check rtw-qcar simulate --params p.txt --method exact -i u.rtw -o a.rtw
check rtw-qcar simulate --params p.txt --method exact --sensor sensor.txt -i u.rtw -o as.rtw
rtw-compare as.rtw a.rtw --channel aba --json | grep -q '"max_abs_error": 0,' &&
  die "--sensor did not change the ABA"
# rmse OUT: the RMSE of u_est against the profile from 10 to 30 s (the start from rest and the
# inverse's integrator settle before; the drift high-pass's end after).
rmse() {
  rtw-convert --to csv -i "$1" | awk -F, 'NR > 1 { t = (NR - 2) / 2667
    if (t >= 10 && t < 30) { e = $NF - $1; s += e * e; n++ } } END { if (n) printf "%.3g\n", sqrt(s / n); else print "none" }'
}
check rtw-qcar invert --params p.txt --method exact --sensor sensor.txt --name u_est --no-trust \
  -i as.rtw -o us.rtw
rtw-info us.rtw | grep -q 'names: profile aba u_est$' || die "invert output channel"
rtw-info us.rtw | grep -q 'history: rtw-qcar invert .*--sensor sensor.txt' || die "no history"
with=$(rmse us.rtw)
check rtw-qcar invert --params p.txt --method exact --name u_est --no-trust -i as.rtw -o u0.rtw
without=$(rmse u0.rtw)
# Against 0.7 mm RMS: the drift high-pass's loss at 1.2 Hz (0.25 Hz cut-off) only, with the
# sensor; the phase lead's 0.25 mm without it.
awk -v a="$with" 'BEGIN { exit !(a < 2e-5) }' || die "--sensor round trip RMSE $with"
awk -v a="$with" -v b="$without" 'BEGIN { exit !(b > 10 * a) }' ||
  die "without --sensor $without, with $with"

printf 'highpass: 0.3\ngain: -1\n' > bad.txt
fails 1 '^rtw-qcar: error: bad.txt: line 2: gain' \
  rtw-qcar invert --params p.txt --sensor bad.txt -i as.rtw -o x.rtw
no_file x.rtw
fails 1 'nosuch.txt: cannot open' rtw-qcar simulate --params p.txt --sensor nosuch.txt -i u.rtw -o x.rtw
no_file x.rtw
fails 1 'bad.txt: line 2' rtw-qcar fit --params p.txt --sensor bad.txt --measured a.rtw -i u.rtw
fails 2 'not for --regularize' \
  rtw-qcar invert --params p.txt --regularize --sensor sensor.txt -i as.rtw -o x.rtw
