# The trust companions (rtw-integrate, rtw-wiener apply, rtw-qcar invert append NAME_valid, and
# NAME_sd where an SD model exists), --no-trust, rtw-calibrate and --sd-model, and bad input.
source "$RTW_SOURCE/tests/programs/lib.sh"

# 60 s at 200 Hz: an ABA of sines at 2, 5.3 and 13 Hz plus a little noise, a speed channel that
# drops below 1 m/s for 2 s, and the sines' double integral (the reference displacement).
awk 'BEGIN { srand(7); pi = 3.141592653589793; print "aba,speed"
  for (i = 0; i < 12000; i++) { t = i / 200
    a = sin(2*pi*2*t + 0.3) + 0.5*sin(2*pi*5.3*t + 1.1) + 0.2*sin(2*pi*13*t + 2) + 0.05*(rand() - 0.5)
    printf "%.17g,%.17g\n", a, (t >= 30 && t < 32) ? 0.5 : 20 } }' >aba.csv
awk 'BEGIN { pi = 3.141592653589793; print "d"
  for (i = 0; i < 12000; i++) { t = i / 200; d = 0
    d -= sin(2*pi*2*t + 0.3) / (2*pi*2)^2; d -= 0.5*sin(2*pi*5.3*t + 1.1) / (2*pi*5.3)^2
    d -= 0.2*sin(2*pi*13*t + 2) / (2*pi*13)^2; printf "%.17g\n", d } }' >d.csv
check rtw-convert --from csv --rate 200 --units 'm/s^2 m/s' -i aba.csv -o aba.rtw
check rtw-convert --from csv --rate 200 --units m -i d.csv -o ref.rtw

# The columns of a stream as CSV, by channel name: cols FILE NAME...
# close_where_valid TRUSTED PLAIN NAME TOL: NAME of the trusted run within TOL of its RMS of the
# plain (--no-trust) run's over the samples NAME_valid marks (the trusted run faded the ends and
# the slow span, the plain one did not: what leaks from them differs).
close_where_valid() {
  rtw-compare "$1" "$2" --channels "$3" "$3" --json >cv.json || die "rtw-compare $1 $2: $(cat cv.json)"
  awk -v r="$(sed -n 's/.*"rmse": *\([^,]*\),.*"rms_b": *\([^,}]*\).*/\1 \2/p' cv.json | awk '{ print $1 / $2 }')" \
    -v tol="$4" 'BEGIN { exit !(r != "" && r < tol) }' || die "$1 and $2 differ where $3 is valid: $(cat cv.json)"
}

cols() {
  local f=$1; shift
  rtw-convert --to csv -i "$f" >cols.csv || die "rtw-convert --to csv $f"
  local list="" n
  for n in "$@"; do
    list="$list${list:+,}$(head -1 cols.csv | tr ',' '\n' | grep -nx -- "$n" | cut -d: -f1)"
  done
  cut -d, -f"$list" cols.csv
}

# rtw-integrate: NAME_valid right after NAME, no NAME_sd without a model; the header records
# the extent; the companions' values: 0 and 1 only, 0 at both ends and over the slow span.
check rtw-integrate --times 2 --channel aba -i aba.rtw -o disp.rtw
rtw-info disp.rtw | grep -q 'names: aba speed aba_displacement aba_displacement_valid$' ||
  die "names after rtw-integrate: $(rtw-info disp.rtw | grep names)"
rtw-info disp.rtw | grep -q 'units: m/s^2 m/s m -$' || die "units after rtw-integrate"
grep -a -q '^trust_aba_displacement: valid where the input from -' disp.rtw ||
  die "the header does not record the extent"
cols disp.rtw aba_displacement_valid | awk 'NR > 1 { v[NR - 2] = $1; n = NR - 1 } END {
  for (i = 0; i < n; i++) if (v[i] != 0 && v[i] != 1) { print "value " v[i]; exit 1 }
  if (v[0] != 0 || v[n - 1] != 0) { print "ends valid"; exit 1 }
  for (i = 6000; i < 6400; i++) if (v[i] != 0) { print "slow sample " i " valid"; exit 1 }
  if (v[3000] != 1 || v[9000] != 1) { print "the middle invalid"; exit 1 } }' ||
  die "aba_displacement_valid values"
# --min-speed 0: the slow span is valid.
check rtw-integrate --times 2 --channel aba --min-speed 0 -i aba.rtw -o fast.rtw
cols fast.rtw aba_displacement_valid | awk 'NR == 6202 { exit !($1 == 1) }' ||
  die "--min-speed 0 still checks the speed"
# --replace: NAME in place, the companions at the end.
check rtw-integrate --times 2 --channel aba --replace -i aba.rtw -o rep.rtw
rtw-info rep.rtw | grep -q 'names: aba_displacement speed aba_displacement_valid$' ||
  die "names with --replace: $(rtw-info rep.rtw | grep names)"

# --no-trust: the stream as before, the estimate's samples unchanged.
check rtw-integrate --times 2 --channel aba --no-trust -i aba.rtw -o plain.rtw
rtw-info plain.rtw | grep -q 'names: aba speed aba_displacement$' || die "names with --no-trust"
! grep -a -q '^trust_' plain.rtw || die "--no-trust records a trust key"
cols plain.rtw aba speed >plain.csv
cols disp.rtw aba speed >disp.csv
same plain.csv disp.csv
# Against the true double integral: the valid samples within 6 % of its RMS (measured 4.7 %),
# better than the plain run over its whole record (25 %: the ends and the slow span).
rel_error() {
  rtw-compare "$1" ref.rtw --channels aba_displacement d --json >re.json || die "rtw-compare $1: $(cat re.json)"
  sed -n 's/.*"rmse": *\([^,]*\),.*"rms_b": *\([^,}]*\).*/\1 \2/p' re.json | awk '{ print $1 / $2 }'
}
trusted=$(rel_error disp.rtw) plain=$(rel_error plain.rtw)
awk -v t="$trusted" -v p="$plain" 'BEGIN { exit !(t < 0.06 && t < p) }' ||
  die "valid samples' error $trusted of the RMS (plain run: $plain)"

# rtw-calibrate on the estimate against the reference: a model --sd-model reads.
check rtw-calibrate --input aba --estimate aba_displacement --reference d --features input:1:20 \
  -o model.sd disp.rtw:ref.rtw
head -1 model.sd | grep -qx RTWS1 || die "the model's first line"
grep -qx 'unit: m' model.sd && grep -qx 'input_unit: m/s^2' model.sd || die "the model's units"
grep -q '^feature: input 1 20 ' model.sd || die "the model's feature"
grep -qx 'fitted_on: disp.rtw:ref.rtw' model.sd || die "fitted_on"
check rtw-integrate --times 2 --channel aba --sd-model model.sd -i aba.rtw -o sd.rtw
rtw-info sd.rtw | grep -q 'names: aba speed aba_displacement aba_displacement_valid aba_displacement_sd$' ||
  die "names with --sd-model: $(rtw-info sd.rtw | grep names)"
rtw-info sd.rtw | grep -q 'units: m/s^2 m/s m - m$' || die "units with --sd-model"
grep -a -q 'sd: the SD model model.sd' sd.rtw || die "the header does not name the SD model"
cols sd.rtw aba_displacement_sd | awk 'NR > 1 && !($1 > 0) { exit 1 }' || die "an SD not positive"
# The model's unit must be the estimate's: one integration gives m/s.
fails 1 'model.sd: the SD model is for m/s\^2 -> m, the estimate is m/s\^2 -> m/s' \
  rtw-integrate --channel aba --sd-model model.sd -i aba.rtw -o bad.rtw
no_file bad.rtw
fails 1 'missing.sd' rtw-integrate --times 2 --channel aba --sd-model missing.sd -i aba.rtw -o bad.rtw
no_file bad.rtw
printf 'RTWS2\nkind: sd\n' >wrong.sd
fails 1 'wrong.sd: not an SD model' rtw-integrate --times 2 --sd-model wrong.sd -i aba.rtw -o bad.rtw
no_file bad.rtw
fails 2 'give --sd-model or --no-trust, not both' \
  rtw-integrate --times 2 --sd-model model.sd --no-trust -i aba.rtw -o bad.rtw
no_file bad.rtw
# The stream has the companion already.
awk -F, 'NR == 1 { print "aba,aba_displacement_valid"; next } { print $1 ",1" }' aba.csv >clash.csv
check rtw-convert --from csv --rate 200 --units 'm/s^2 -' -i clash.csv -o clash.rtw
fails 1 "clash.rtw: .*'aba_displacement_valid' already" \
  rtw-integrate --times 2 --channel aba -i clash.rtw -o bad.rtw
no_file bad.rtw

# rtw-calibrate's bad usage and bad data.
fails 2 'give the input channel with --input' \
  rtw-calibrate --estimate aba_displacement --reference d -o bad.sd disp.rtw:ref.rtw
no_file bad.sd
fails 2 'give the reference channel with --reference' \
  rtw-calibrate --input aba --estimate aba_displacement -o bad.sd disp.rtw:ref.rtw
no_file bad.sd
fails 2 "'disp.rtw': ESTIMATE:REFERENCE expected" \
  rtw-calibrate --input aba --estimate aba_displacement --reference d -o bad.sd disp.rtw
no_file bad.sd
fails 2 '--features: the source is input or estimate' \
  rtw-calibrate --input aba --estimate aba_displacement --reference d --features output:1:2 \
  -o bad.sd disp.rtw:ref.rtw
no_file bad.sd
fails 1 'disp.rtw: .*no channel' \
  rtw-calibrate --input aba --estimate nothing --reference d -o bad.sd disp.rtw:ref.rtw
no_file bad.sd
fails 1 'nothere.rtw' \
  rtw-calibrate --input aba --estimate aba_displacement --reference d -o bad.sd disp.rtw:nothere.rtw
no_file bad.sd

# rtw-wiener apply: its own SD model by default, NAME_valid and NAME_sd after NAME.
awk 'BEGIN { srand(3); print "x,y"; for (i = 0; i < 12000; i++) { x[i] = rand() - 0.5 }
  for (i = 0; i < 12000; i++) { y = 0.5 * x[i] + (i > 0 ? 0.3 * x[i - 1] : 0) + 0.01 * (rand() - 0.5)
    printf "%.17g,%.17g\n", x[i], y } }' >xy.csv
check rtw-convert --from csv --rate 200 --units 'm/s^2 m' -i xy.csv -o xy.rtw
check rtw-wiener fit --train xy.rtw --input x --target y -o r.txt
check rtw-wiener apply --response r.txt --channel x -i xy.rtw -o w.rtw
rtw-info w.rtw | grep -q 'names: x y x_wiener x_wiener_valid x_wiener_sd$' ||
  die "names after rtw-wiener apply: $(rtw-info w.rtw | grep names)"
rtw-info w.rtw | grep -q 'units: m/s^2 m m - m$' || die "units after rtw-wiener apply"
grep -a -q "sd: the method's own model" w.rtw || die "the header does not say whose SD model"
check rtw-wiener apply --response r.txt --channel x --no-trust -i xy.rtw -o wplain.rtw
rtw-info wplain.rtw | grep -q 'names: x y x_wiener$' || die "names with --no-trust"
close_where_valid w.rtw wplain.rtw x_wiener 0.01
# --sd-model replaces the own model (its units match: m/s^2 -> m).
check rtw-wiener apply --response r.txt --channel x --sd-model model.sd -i xy.rtw -o wsd.rtw
grep -a -q 'sd: the SD model model.sd' wsd.rtw || die "rtw-wiener apply --sd-model"

# rtw-qcar invert: profile_valid after profile; no SD without a model.
rtw-qcar params --example >p.txt || die "params --example"
check rtw-qcar invert --params p.txt --channel aba -i aba.rtw -o inv.rtw
rtw-info inv.rtw | grep -q 'names: aba speed profile profile_valid$' ||
  die "names after rtw-qcar invert: $(rtw-info inv.rtw | grep names)"
grep -a -q '^trust_profile: valid where' inv.rtw || die "the header does not record the extent"
check rtw-qcar invert --params p.txt --channel aba --no-trust -i aba.rtw -o invplain.rtw
rtw-info invplain.rtw | grep -q 'names: aba speed profile$' || die "rtw-qcar invert --no-trust"
close_where_valid inv.rtw invplain.rtw profile 0.1  # measured 0.071
exit 0
