# rtw-integrate against SciPy: the default spectral integrator (numpy's irfft of the same
# response, convolved) and --method trapezoid (cumulative_trapezoid + sosfiltfilt high-pass);
# units, bad input. tests/programs/one_band.sh measures the responses with a sine sweep.
source "$RTW_SOURCE/tests/programs/dsp_lib.sh"

# in.rtw is 0.375 s (the SciPy goldens), shorter than a period of the drift high-pass. The
# goldens are the whole record's values: --no-trust, since every sample of so short a record is
# within the integrator's response of an end (NAME_valid 0), which rtw-compare would not score.
check rtw-integrate --allow-short --no-trust -i in.rtw -o v.rtw
close prog_integrate1 v.rtw aba_velocity 1e-9 2667
rtw-info v.rtw | grep -q 'names: aba position aba_velocity$' || die "names after one integration"
rtw-info v.rtw | grep -q 'units: m/s^2 m m/s$' || die "units after one integration"
rtw-compare v.rtw in.rtw --channel position --json | grep -q '"max_abs_error": 0,' ||
  die "the position channel was changed"
check rtw-integrate --allow-short --no-trust --times 2 --channel aba -i in.rtw -o d.rtw
close prog_integrate2 d.rtw aba_displacement 1e-9 2667
rtw-info d.rtw | grep -q 'units: m/s^2 m m$' || die "units after two integrations"
check rtw-integrate --allow-short --no-trust --method trapezoid -i in.rtw -o v.rtw
close prog_integrate_trap1 v.rtw aba_velocity 1e-9 2667
check rtw-integrate --allow-short --no-trust --method trapezoid --times 2 --channel aba -i in.rtw -o d.rtw
close prog_integrate_trap2 d.rtw aba_displacement 1e-9 2667
fails 2 '--method must be spectral or trapezoid' rtw-integrate --method simpson -i in.rtw -o out.rtw
fails 2 '--highpass 0 needs --method trapezoid' rtw-integrate --highpass 0 -i in.rtw -o out.rtw
no_file out.rtw

fails 2 '--times must be 1 or 2' rtw-integrate --times 3 -i in.rtw -o out.rtw
no_file out.rtw
fails 2 'Nyquist' rtw-integrate --highpass 5000 -i in.rtw -o out.rtw
no_file out.rtw
printf 'aba\n1\nnan\n' >nan.csv
check rtw-convert --from csv --rate 100 -i nan.csv -o nan.rtw
fails 1 'nan.rtw' rtw-integrate -i nan.rtw -o out.rtw
no_file out.rtw
printf 'aba\n1\n2\n3\n' >short.csv
check rtw-convert --from csv --rate 100 -i short.csv -o short.rtw
fails 1 'short.rtw: the record, 0.03 s \(3 samples\), is shorter than the 1 s \(100 samples\) it needs: one period of the drift high-pass \(--highpass\) at 1 Hz' \
  rtw-integrate --method trapezoid -i short.rtw -o out.rtw
no_file out.rtw
# The padding of the drift high-pass (9 samples) must fit even where a period does.
fails 1 'short.rtw: .*pad length 9 of the drift high-pass' \
  rtw-integrate --method trapezoid --highpass 40 -i short.rtw -o out.rtw
no_file out.rtw
check rtw-integrate --no-trust --method trapezoid --highpass 0 -i short.rtw -o out.rtw  # plain trapezoid: 0, 1.5/100, 4/100
rtw-convert --to csv -i out.rtw | awk -F, 'NR == 4 { exit !($2 == 0.04) }' || die "trapezoid values"

# --differentiate: the central second difference of t^2 (rate 10: t = 0, 0.1, 0.2, 0.3) is 2
# inside, 0 at the ends (odd reflection); named NAME_derivative2, in m/s^2.
printf 'p\n0\n0.01\n0.04\n0.09\n' >sq.csv
check rtw-convert --from csv --rate 10 --units m -i sq.csv -o sq.rtw
check rtw-integrate --differentiate --times 2 -i sq.rtw -o dd.rtw
check rtw-integrate --no-trust --differentiate --times 2 -i sq.rtw -o ddv.rtw
rtw-info dd.rtw | grep -q 'names: p p_derivative2 p_derivative2_valid$' || die "--differentiate name"
rtw-info dd.rtw | grep -q 'units: m m/s^2 -$' || die "--differentiate unit"
rtw-convert --to csv -i ddv.rtw | awk -F, 'NR > 1 { v[NR] = $2 } END {
  for (i = 3; i <= 4; i++) if (v[i] < 2 - 1e-9 || v[i] > 2 + 1e-9) exit 1
  exit !(v[2] == 0 && v[5] < 1e-12 && v[5] > -1e-12) }' || die "second difference values"
fails 2 "--highpass is for integration" rtw-integrate --differentiate --highpass 1 -i sq.rtw -o bad.rtw
no_file bad.rtw
exit 0
