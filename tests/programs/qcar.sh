# rtw-qcar: params, simulate, invert, fit, and every bad input it must refuse.
. "$(dirname "$0")/lib.sh"

rtw-qcar params --example > p.txt || die "params --example failed"
grep -q '^m_us: 750' p.txt || die "example params lack m_us"

# A profile: sines at 3, 40 and 150 Hz (metres), 4 s at 2667 Hz.
awk 'BEGIN { print "profile"; pi = 3.141592653589793;
  for (i = 0; i < 10668; i++) { t = i / 2667;
    printf "%.17g\n", 1e-3*sin(2*pi*3*t) + 1e-4*sin(2*pi*40*t+0.5) + 1e-5*sin(2*pi*150*t+1) } }' > u.csv
check rtw-convert --from csv --rate 2667 --units m -i u.csv -o u.rtw

# simulate: CVODE with the linear input (a stop at every sample) and the exact discretisation
# agree; header keeps rate/start, adds history; the ABA is appended to the input channels (the
# output-channel policy).
rel_rms() {  # rel_rms A B: relative RMS difference of the aba channels
  rtw-compare "$1" "$2" --channel aba --json > cmp.json
  sed -n 's/.*"rmse": *\([^,]*\),.*"rms_b": *\([^,}]*\).*/\1 \2/p' cmp.json | awk '{ print $1 / $2 }'
}
check rtw-qcar simulate --params p.txt --interpolant linear --multistep bdf --linear-solver dense \
  --rtol 1e-10 --atol 1e-14 -i u.rtw -o a.rtw
check rtw-qcar simulate --params p.txt --method exact -i u.rtw -o ae.rtw
rel=$(rel_rms a.rtw ae.rtw)
[ -n "$rel" ] || die "no comparison: $(cat cmp.json)"
awk -v r="$rel" 'BEGIN { exit !(r < 1e-6) }' || die "cvode vs exact relative RMS $rel"
# The default, the cubic input: it differs from the first-order hold by the interpolants'
# difference, about (w T)^2 / 12 of the 150 Hz sine's share.
check rtw-qcar simulate --params p.txt -i u.rtw -o ac.rtw
relc=$(rel_rms ac.rtw ae.rtw)
awk -v r="$relc" 'BEGIN { exit !(r > 1e-5 && r < 5e-3) }' || die "cubic vs exact relative RMS $relc"
fails 2 "--interpolant must be cubic or linear" rtw-qcar simulate --params p.txt --interpolant spline -i u.rtw
rtw-info a.rtw > info.txt
grep -q 'names: profile aba$' info.txt || die "output channels not profile aba"
grep -q 'units: m m/s^2$' info.txt || die "output unit not m/s^2"
grep -q 'rate: 2667' info.txt || die "rate changed"
grep -q 'history: rtw-qcar simulate' info.txt || die "no history line"
check rtw-qcar simulate --params p.txt --method exact --states -i u.rtw -o s.rtw
rtw-info s.rtw | grep -q 'names: profile aba x_s x_us v_s v_us f_contact' || die "--states channels"
check rtw-qcar simulate --params p.txt --multistep adams --linear-solver band -i u.rtw -o aa.rtw

# invert: the exact round trip recovers the profile (its 3 Hz part survives the 1 Hz high-pass);
# --no-trust: the record starts at rest like the simulation, which the fade of its ends would
# spoil (the inverse as computed, not as trusted).
check rtw-qcar invert --params p.txt --method exact --name u_est --no-trust -i ae.rtw -o ur.rtw
rtw-compare ur.rtw u.rtw --channels u_est profile --json > inv.json
corr=$(sed -n 's/.*"correlation": *\([^,}]*\).*/\1/p' inv.json)
awk -v c="$corr" 'BEGIN { exit !(c > 0.999) }' || die "round-trip correlation $corr"
rtw-info ur.rtw | grep -q 'names: profile aba u_est$' || die "invert output channel"
check rtw-qcar invert --params p.txt --method exact --name u_est -i ae.rtw -o urt.rtw
rtw-info urt.rtw | grep -q 'names: profile aba u_est u_est_valid$' || die "invert output channels"

# Nonlinear (Hertzian contact) forward and inverse with CVODE; exact refuses it.
sed 's/^c_h: .*/c_h: 1e11/' p.txt > hertz.txt
check rtw-qcar simulate --params hertz.txt -i u.rtw -o ah.rtw
check rtw-qcar invert --params hertz.txt --name u_est --no-trust -i ah.rtw -o uh.rtw
rtw-compare uh.rtw u.rtw --channels u_est profile --json > invh.json
corr=$(sed -n 's/.*"correlation": *\([^,}]*\).*/\1/p' invh.json)
awk -v c="$corr" 'BEGIN { exit !(c > 0.999) }' || die "Hertz round-trip correlation $corr"
fails 2 "need the LTI model" rtw-qcar invert --params hertz.txt --method exact -i ah.rtw
fails 2 "needs the LTI model" rtw-qcar simulate --params hertz.txt --method exact -i u.rtw

# Unstable inverse: negative damping (allowed only with --allow-negative).
sed 's/^c: .*/c: -2e4/' p.txt > neg.txt
fails 1 "parameter 'c' is negative" rtw-qcar invert --params neg.txt -i ae.rtw -o x.rtw
fails 1 "unstable.*positive real part: 2\.5.*--regularize" \
  rtw-qcar invert --params neg.txt --allow-negative --name u_est -i ae.rtw -o x.rtw
no_file x.rtw
check rtw-qcar invert --params neg.txt --allow-negative --regularize --name u_est -i ae.rtw -o reg.rtw
rtw-info reg.rtw | grep -q ' 0$' || die "regularised answer has nonfinite samples"

# Params files: missing, negative, unknown, repeated key; a missing file.
grep -v '^k_us' p.txt > missing.txt
fails 1 "missing.txt: parameter 'k_us' missing" rtw-qcar simulate --params missing.txt -i u.rtw
sed 's/^k_s: .*/k_s: -1/' p.txt > negative.txt
fails 1 "negative.txt: line [0-9]+: parameter 'k_s' is negative" rtw-qcar simulate --params negative.txt -i u.rtw
{ cat p.txt; echo 'mass: 3'; } > unknown.txt
fails 1 "unknown parameter 'mass'" rtw-qcar simulate --params unknown.txt -i u.rtw
{ cat p.txt; echo 'm_s: 3'; } > repeated.txt
fails 1 "parameter 'm_s' repeated" rtw-qcar simulate --params repeated.txt -i u.rtw
fails 1 "nothere.txt: cannot open" rtw-qcar simulate --params nothere.txt -i u.rtw
fails 2 "needs --params" rtw-qcar simulate -i u.rtw

# Bad streams: space domain, wrong unit, usage.
check rtw-convert --from csv --rate 500 --domain space --units m -i u.csv -o space.rtw
fails 1 "space.rtw: space-domain input" rtw-qcar simulate --params p.txt -i space.rtw -o x.rtw
fails 1 "space.rtw: space-domain input" rtw-qcar fit -i space.rtw --measured ae.rtw
no_file x.rtw
check rtw-convert --from csv --rate 2667 --units mm -i u.csv -o mm.rtw
fails 1 "unit 'mm', expected m" rtw-qcar simulate --params p.txt -i mm.rtw
fails 2 "--method must be" rtw-qcar simulate --params p.txt --method rk4 -i u.rtw
fails 2 "unknown command" rtw-qcar simulat --params p.txt -i u.rtw
fails 2 "--states is for simulate" rtw-qcar invert --params p.txt --states -i ae.rtw

# fit: mismatched rates and lengths between u and a.
head -n 5001 u.csv > short.csv
check rtw-convert --from csv --rate 2667 --units m -i short.csv -o ushort.rtw
fails 1 "samples, but" rtw-qcar fit -i ushort.rtw --measured ae.rtw
check rtw-convert --from csv --rate 2000 --units m -i u.csv -o u2000.rtw
fails 1 "rate 2667 differs from 2000" rtw-qcar fit -i u2000.rtw --measured ae.rtw
fails 2 "unknown parameter 'mass'" rtw-qcar fit -i u.rtw --measured ae.rtw --fix mass
fails 1 "u.rtw: one channel only: give the measured acceleration with --measured" rtw-qcar fit -i u.rtw
fails 2 "--free-scale or --fix" rtw-qcar fit -i u.rtw --measured ae.rtw --fix m_s --free-scale

# fit from a start 3x off recovers the parameters (noiseless, exact simulation).
awk '/^m_s:/ { print "m_s: 12000"; next } /^k_s:/ { print "k_s: 5e5"; next }
     /^c:/ { print "c: 6e4"; next } /^k_us:/ { print "k_us: 3e8"; next } { print }' p.txt > start.txt
rtw-qcar fit -i u.rtw --measured ae.rtw --params start.txt > fitted.txt 2> report.txt ||
  die "fit failed: $(cat report.txt)"
grep -q 'held: m_us = 750' report.txt || die "fit does not say m_us is held: $(cat report.txt)"
grep -q 'inverse: stable' report.txt || die "no inverse stability in the report"
grep -q 'RMSE' report.txt || die "no RMSE in the report"
for kv in m_s:4000 k_s:1500000 c:20000 k_us:100000000; do
  k=${kv%%:*} want=${kv#*:}
  got=$(sed -n "s/^$k: //p" fitted.txt)
  awk -v g="$got" -v w="$want" 'BEGIN { d = g / w - 1; exit !(d < 0.01 && d > -0.01) }' ||
    die "fit $k = $got, want $want"
done
# One stream holding both channels (simulate keeps the profile) gives the same fit, written
# with -o like every other program's output.
check rtw-qcar fit -i ae.rtw --u profile --a aba --params start.txt --quiet -o fitted2.txt
same fitted.txt fitted2.txt
# --fit-span: the fit on the first 2 s of the 4 s stream is the fit on a stream of those 2 s
# (cut through CSV, which round-trips f64 exactly), and says on what it was fitted.
rtw-convert --to csv -i ae.rtw | head -n 5335 > ae2.csv
check rtw-convert --from csv --rate 2667 --units 'm m/s^2' -i ae2.csv -o ae2.rtw
check rtw-qcar fit -i ae2.rtw --u profile --a aba --params start.txt --quiet -o fit2s.txt
rtw-qcar fit -i ae.rtw --u profile --a aba --params start.txt --quiet --fit-span 2 \
  -o fitspan.txt 2> span.txt || die "fit --fit-span failed: $(cat span.txt)"
same <(grep -v '^#' fit2s.txt) <(grep -v '^#' fitspan.txt)
grep -q 'on the first 2 s of 4 s (--fit-span)' fitspan.txt || die "no span in: $(head -1 fitspan.txt)"
grep -q 'rtw-qcar: fit on the first 2 s of 4 s' span.txt || die "no span on stderr: $(cat span.txt)"
grep -q 'fit-span' fit2s.txt && die "a whole-stream fit mentions --fit-span"
fails 2 "--fit-span must be positive" rtw-qcar fit -i ae.rtw --u profile --a aba --fit-span 0
fails 1 "nothere.rtw: cannot open" rtw-qcar fit -i nothere.rtw --params start.txt -o fitted3.txt
no_file fitted3.txt
# The fitted file is a params file.
check rtw-qcar simulate --params fitted.txt --method exact -i u.rtw -o af.rtw
# --quiet: nothing on stderr.
rtw-qcar fit -i u.rtw --measured ae.rtw --params start.txt --quiet > /dev/null 2> quiet.txt
[ ! -s quiet.txt ] || die "--quiet printed: $(cat quiet.txt)"
echo "cvode vs exact $rel, round-trip correlation $corr"
