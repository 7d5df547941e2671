# rtw-qcar smooth: the Kalman/RTS smoother recovers a profile the quarter car was simulated on,
# its SD follows the noise it is told of, and every bad input it must refuse.
. "$(dirname "$0")/lib.sh"

rtw-qcar params --example > p.txt || die "params --example failed"
# A profile of sines at 3, 40 and 150 Hz (metres) and a constant 20 m/s, 12 s at 2667 Hz.
awk 'BEGIN { print "profile,speed"; pi = 3.141592653589793;
  for (i = 0; i < 32004; i++) { t = i / 2667;
    printf "%.17g,20\n", 1e-3*sin(2*pi*3*t) + 1e-4*sin(2*pi*40*t+0.5) + 1e-5*sin(2*pi*150*t+1) } }' > u.csv
check rtw-convert --from csv --rate 2667 --units 'm m/s' -i u.csv -o u.rtw
check rtw-qcar simulate --params p.txt --method exact --channel profile -i u.rtw -o a.rtw

# Told of almost no noise, the smoother gives the profile back where it is valid; the columns
# are profile, profile_sd (its own) and profile_valid, after the input's.
printf 'noise_density: 1e-14\n' > quiet.txt
check rtw-qcar smooth --params p.txt --prior quiet.txt --name estimate -i a.rtw -o s.rtw
rtw-info s.rtw > info.txt
grep -q 'names: profile speed aba estimate estimate_sd estimate_valid$' info.txt ||
  die "smooth output channels: $(grep names: info.txt)"
grep -q "trust_estimate: .*sd: the estimator's own" info.txt || die "trust header: $(grep trust_ info.txt)"
rtw-compare s.rtw u.rtw --channels estimate profile --json > cmp.json
corr=$(sed -n 's/.*"correlation": *\([^,}]*\).*/\1/p' cmp.json)
frac=$(sed -n 's/.*"valid_fraction": *\([^,}]*\).*/\1/p' cmp.json)
awk -v c="$corr" 'BEGIN { exit !(c > 0.999) }' || die "smoothed profile correlation $corr"
awk -v f="$frac" 'BEGIN { exit !(f > 0.6 && f < 1) }' || die "valid fraction $frac"

# The SD: in metres, positive, and larger when the model is told of more noise.
sd_mean() { rtw-info "$1" | awk '$1 == "estimate_sd" { print $5 }'; }
printf 'noise_density: 1e-6\n' > noisy.txt
check rtw-qcar smooth --params p.txt --prior noisy.txt --name estimate -i a.rtw -o n.rtw
q=$(sd_mean s.rtw); n=$(sd_mean n.rtw)
awk -v q="$q" -v n="$n" 'BEGIN { exit !(q > 0 && n > 3 * q) }' || die "SD quiet $q, noisy $n"
rtw-info s.rtw | grep -q '^ *estimate_sd m ' || die "SD unit"

# fit --objective profile: the vehicle and the prior's level that serve the smoother best on a
# pair, from a start off by a factor 2 in k_us; the params file carries the fitted prior and
# the SD's calibration, --prior-out the prior as a file the smoother reads.
sed 's/^k_us: 1e8 /k_us: 2e8 /' p.txt > off.txt
grep -q '^k_us: 2e8 ' off.txt || die "off.txt"
check rtw-qcar fit --objective profile --params off.txt -u profile -a aba --fit-span 4 \
  --global-evals 0 --max-iterations 8 --quiet --prior-out fitted.prior -i a.rtw -o fitted.txt
grep -q "^# rtw-qcar fit on the first 4 s of 12 s (--fit-span): RMSE .* m (the smoother's profile" fitted.txt ||
  die "fit comment: $(head -1 fitted.txt)"
grep -q '^# the posterior SD calibrated on the pair: every noise intensity scaled by ' fitted.txt ||
  die "no calibration line"
grep -q '^# prior_a_v: ' fitted.txt || die "no prior comment"
fit_rmse=$(sed -n '1s/.*: RMSE \([^ ]*\) m (.*/\1/p' fitted.txt)
zero_rmse=$(sed -n '1s/.*predicting zero: RMSE \([^ ]*\) m$/\1/p' fitted.txt)
awk -v f="$fit_rmse" -v z="$zero_rmse" 'BEGIN { exit !(f > 0 && f < 0.1 * z) }' ||
  die "fit RMSE $fit_rmse against zero's $zero_rmse"
check rtw-qcar smooth --params fitted.txt --prior fitted.prior --name estimate -i a.rtw -o fs.rtw
fails 2 "--objective must be aba or profile" rtw-qcar fit --objective nope -u profile -a aba -i a.rtw
fails 2 "--prior-out needs --output-only or --objective profile" \
  rtw-qcar fit -u profile -a aba --global-evals 0 --max-iterations 1 --prior-out x.prior -i a.rtw
no_file x.prior
check rtw-convert --from csv --rate 2667 --units m -i <(cut -d, -f1 u.csv | head -3000) -o u1.rtw
check rtw-qcar simulate --params p.txt --method exact -i u1.rtw -o a1.rtw
fails 1 "a1.rtw: no channel 'speed'" rtw-qcar fit --objective profile -u profile -a aba -i a1.rtw

# Bad input: no speed channel, a bad prior file, bad options.
check rtw-qcar simulate --params p.txt --method exact --channel profile --replace -i u.rtw -o a2.rtw
fails 1 "a1.rtw: no channel 'speed'" rtw-qcar smooth --params p.txt --channel aba -i a1.rtw
printf 'a_v: 1e-7\nw_x: 3\n' > badprior.txt
fails 1 "badprior.txt: line 2: unknown key 'w_x'" rtw-qcar smooth --params p.txt --prior badprior.txt -i a.rtw -o out.rtw
printf 'noise_density: 0\n' > zero.txt
fails 1 "zero.txt: line 1: 'noise_density' must be positive" rtw-qcar smooth --params p.txt --prior zero.txt -i a.rtw
fails 2 "--lag and --block must be positive" rtw-qcar smooth --params p.txt --lag 0 -i a.rtw
fails 2 "needs --params" rtw-qcar smooth -i a.rtw
fails 2 "own SD" rtw-qcar smooth --params p.txt --sd-model p.txt -i a.rtw
no_file out.rtw
