# rtw-qcar fit --output-only: the params file and the prior file it writes, the options it
# refuses. (Recovery of known parameters: tests/unit/test_qcar_identify.cpp.)
. "$(dirname "$0")/lib.sh"

# A red profile at 7 m/s (20 s at 2667 Hz) through the example quarter car, with a speed
# channel; a second stream whose speed is below 1 m/s.
rtw-qcar params --example > p.txt || die "params --example failed"
awk 'BEGIN { srand(5); print "profile,speed,slow"; x = 0;
  for (i = 0; i < 53340; i++) { x = 0.995 * x + 1e-6 * (rand() - 0.5);
    printf "%.17g,7,0.5\n", x + 1e-8 * (rand() - 0.5) } }' > u.csv
check rtw-convert --from csv --rate 2667 --units m,m/s,m/s -i u.csv -o u.rtw
check rtw-qcar simulate --params p.txt --method exact -i u.rtw -o a.rtw
printf 'highpass: 0.31831 0.1\n' > sensor.txt

rtw-qcar fit --output-only -i a.rtw --sensor sensor.txt --global-evals 200 --local-evals 300 \
  --prior-out prior.txt -o fitted.txt 2> report.txt || die "fit --output-only failed: $(cat report.txt)"
grep -q '^rtw-qcar: output-only: -log L .* 8 windows (0 skipped)' report.txt ||
  die "report: $(cat report.txt)"
grep -q '^# rtw-qcar fit --output-only' fitted.txt || die "no header comment: $(head -1 fitted.txt)"
grep -q '^# prior_a_v: ' fitted.txt || die "no prior in the params file"
grep -q '^# c/m_us: ' fitted.txt || die "no c/m_us ratio in the params file"
for k in a_v w_c w_r a_r w_b band_low noise_density; do
  grep -q "^$k: " prior.txt || die "prior file lacks $k: $(cat prior.txt)"
done
# The prior file is one that smooth reads (rtw-prior(5)).
check rtw-qcar smooth --params fitted.txt --prior prior.txt --sensor sensor.txt --channel aba --name smoothed -i a.rtw -o sm.rtw
# The params file is one that invert reads.
check rtw-qcar invert --params fitted.txt --method exact --channel aba --name profile_est -i a.rtw -o inv.rtw
# --quiet: the same file.
check rtw-qcar fit --output-only -i a.rtw --sensor sensor.txt --global-evals 200 --local-evals 300 \
  --quiet -o fitted2.txt
same fitted.txt fitted2.txt

# --prior: the start of the prior, its keys carried; --datasheet-noise: its noise density
# written, not the fitted one; --calibrate-sd: every intensity then scaled by the one alpha
# the params file records (noise, a_v by alpha, the support's level by its root).
printf 'support_spacing: 0.7\nsupport_level: 0.02\nnoise_density: 3e-5\n' > start.prior
check rtw-qcar fit --output-only -i a.rtw --sensor sensor.txt --prior start.prior --fit-support \
  --datasheet-noise --global-evals 100 --local-evals 300 --prior-out ds.prior --quiet -o ds.txt
grep -q '^noise_density: 3e-05$' ds.prior || die "--datasheet-noise: $(cat ds.prior)"
grep -q '^support_spacing: 0.7$' ds.prior || die "--prior's spacing not kept: $(cat ds.prior)"
check rtw-qcar fit --output-only -i a.rtw --sensor sensor.txt --prior start.prior --fit-support \
  --datasheet-noise --calibrate-sd --global-evals 100 --local-evals 300 --prior-out cal.prior \
  --quiet -o cal.txt
alpha=$(sed -n 's/^# the posterior SD calibrated on the ABA alone (method of moments): every noise intensity scaled by \([^ ]*\) .*/\1/p' cal.txt)
[ -n "$alpha" ] || die "--calibrate-sd: no scale in $(cat cal.txt)"
/usr/bin/python3 - "$alpha" ds.prior cal.prior <<'PY' || die "--calibrate-sd: $(cat ds.prior cal.prior)"
import math, sys
alpha = float(sys.argv[1])
ds, cal = ({k: float(v) for k, v in (l.split(": ") for l in open(f) if not l.startswith("#"))}
           for f in sys.argv[2:4])
assert 0 < alpha and math.isfinite(alpha), alpha
for k, power in (("noise_density", 1), ("a_v", 1), ("support_level", 0.5)):
    assert math.isclose(cal[k], ds[k] * alpha ** power, rel_tol=1e-9), (k, cal[k], ds[k], alpha)
PY
check rtw-qcar smooth --params cal.txt --prior cal.prior --sensor sensor.txt --channel aba --name smoothed -i a.rtw -o cal.rtw
fails 1 "noprior.txt" rtw-qcar fit --output-only -i a.rtw --prior noprior.txt

# --journeys: a second stream's windows add to the likelihood.
rtw-qcar fit --output-only -i a.rtw --journeys a.rtw --sensor sensor.txt --global-evals 200 \
  --local-evals 300 -o two.txt 2> report2.txt || die "--journeys failed: $(cat report2.txt)"
grep -q '16 windows (0 skipped)' report2.txt || die "--journeys report: $(cat report2.txt)"
grep -q 'on 2 streams (-i and --journeys)' two.txt || die "--journeys header: $(head -1 two.txt)"
check rtw-resample --rate 2000 -i a.rtw -o a2000.rtw
fails 1 "a2000.rtw: rate 2000 differs from 2667 of a.rtw" \
  rtw-qcar fit --output-only -i a.rtw --journeys a2000.rtw
fails 2 "--journeys needs --output-only" rtw-qcar fit -i a.rtw --journeys a.rtw
fails 2 "--calibrate-sd needs --output-only" rtw-qcar fit -i a.rtw --calibrate-sd
fails 2 "--fit-support needs --output-only" rtw-qcar fit -i a.rtw --fit-support
fails 2 "--output-only reads one stream" rtw-qcar fit --output-only -i a.rtw --measured a.rtw
fails 1 "a.rtw: .*no window of 4 s with a steady speed above 1 m/s" \
  rtw-qcar fit --output-only -i a.rtw --speed slow -o none.txt
no_file none.txt
fails 1 "a.rtw: .*'nospeed'" rtw-qcar fit --output-only -i a.rtw --speed nospeed
fails 1 "has unit 'm', expected m/s" rtw-qcar fit --output-only -i a.rtw --speed profile
fails 1 "nosensor.txt" rtw-qcar fit --output-only -i a.rtw --sensor nosensor.txt
fails 2 "--local-evals must be >= 1" rtw-qcar fit --output-only -i a.rtw --local-evals 0
fails 2 "band needs 0 < LO < HI" rtw-qcar fit --output-only -i a.rtw --f-lo 600
fails 2 "unknown parameter 'a_x'" rtw-qcar fit --output-only -i a.rtw --bounds a_x=1:2
echo "qcar_output_only: ok"
