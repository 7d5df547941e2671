# rtw-train's defaults on a plain linear quarter-car data set: 120 s of training data
# at 2667 Hz, the profile a sum of 80 sines (2-200 Hz, amplitude ~ 1/f), the ABA simulated by
# the quarter car of `rtw-qcar params --example` (exact discretisation) plus 2 % white noise.
# A linear inverse is almost exact here; the trained encoder must reach a held-out profile
# error below 0.2 x the profile's standard deviation (0.61 without the linear paths).
source "$RTW_SOURCE/tests/programs/lib.sh"

rtw-qcar params --example >qcar.params
# profile SECONDS SEED: the profile (m) as a stream, channel 'rail'.
profile() {
  awk -v n="$(($1 * 2667))" -v seed="$2" 'BEGIN {
    srand(seed); pi = atan2(0, -1); K = 80
    for (k = 0; k < K; k++) {
      f = 2 * exp(log(100) * rand()); w[k] = 2 * pi * f / 2667; p[k] = 2 * pi * rand(); A[k] = 2e-5 / f
    }
    print "rail"
    for (t = 0; t < n; t++) { u = 0; for (k = 0; k < K; k++) u += A[k] * sin(w[k] * t + p[k]); printf "%.9g\n", u }
  }' | rtw-convert --from csv --rate 2667 --units m
}
# journey SECONDS SEED OUT: aba (the quarter car, plus white noise of 2 % of its RMS) and rail.
journey() {
  profile "$1" "$2" | rtw-qcar simulate --params qcar.params --method exact --channel rail |
    rtw-convert --to csv | awk -F, -v seed="$2" '
      NR == 1 { next }
      { u[NR] = $1; a[NR] = $2; s += $2 * $2; n++ }
      END {
        srand(seed + 1000); sd = 0.02 * sqrt(s / n); pi = atan2(0, -1); print "aba,rail"
        for (i = 2; i <= n + 1; i++) {
          z = sqrt(-2 * log(1 - rand())) * cos(2 * pi * rand()); printf "%.9g,%.9g\n", a[i] + sd * z, u[i]
        }
      }' | rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -o "$3"
}
journey 120 1 train.rtw
journey 30 2 val.rtw
journey 30 3 test.rtw

check rtw-train --train train.rtw --val val.rtw --input aba --target rail -o m.rtwm
check rtw-cnn --model m.rtwm --encode -i test.rtw -o est.rtw
rmse=$(rtw-compare est.rtw est.rtw --channels profile rail | awk 'NR == 2 { print $4 }')
sd=$(rtw-info --json test.rtw | python3 -c '
import json, sys
c = [c for c in json.load(sys.stdin)["channels"] if c["name"] == "rail"][0]
print((c["rms"] ** 2 - c["mean"] ** 2) ** 0.5)')
ratio=$(awk -v a="$rmse" -v b="$sd" 'BEGIN { print a / b }')
echo "held-out profile RMSE $rmse m, standard deviation $sd m: ratio $ratio"
awk -v r="$ratio" 'BEGIN { exit !(r < 0.2) }' || die "held-out profile error $ratio x the standard deviation, not below 0.2"

# The physics terms on data that are a quarter car: with the true vehicle (--physics qcar) the
# model's physics ABA is that vehicle on its profile, nearer the measured ABA than the second
# derivative's (an axle that follows the rail); the profile stays as accurate as the default's.
score() { rtw-compare "$1" "$1" --channels "$2" "$3" | awk 'NR == 2 { print $4 }'; }
check rtw-train --train train.rtw --val val.rtw --input aba --target rail --physics qcar --params qcar.params -o mq.rtwm
check rtw-train --train train.rtw --val val.rtw --input aba --target rail --physics second-derivative -o md.rtwm
check rtw-cnn --model mq.rtwm --both -i test.rtw -o bq.rtw
check rtw-cnn --model md.rtwm --both -i test.rtw -o bd.rtw
pq=$(score bq.rtw profile rail) aq=$(score bq.rtw aba_physics aba) ad=$(score bd.rtw aba_physics aba)
echo "quarter-car physics: profile RMSE $pq m, physics ABA RMSE $aq m/s^2; second derivative: $ad m/s^2"
awk -v a="$aq" -v d="$ad" 'BEGIN { exit !(a < 0.95 * d) }' ||
  die "the quarter car's physics ABA ($aq) is not below 0.95 x the second derivative's ($ad)"
awk -v q="$pq" -v p="$rmse" 'BEGIN { exit !(q < 1.05 * p) }' ||
  die "the quarter-car model's profile RMSE $pq is above 1.05 x the default's $rmse"
