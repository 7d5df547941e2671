# rtw-integrate --sensor: the IEPE chain deconvolved before integrating, against SciPy. The input
# (tools/dev/make_golden_sensor.py) is a sum of sines' acceleration recorded through the two
# analog high-passes (scipy.signal.lsim); the double integral with --sensor equals the sum of
# sines times the drift high-pass's zero-phase magnitude ((r^4 / (1 + r^4))^2, r = f / 0.25 Hz),
# computed here, to 1e-8 m (amplitudes 0.1-1 mm) away from the record's start from rest and its
# end (15-85 s); the truth itself within the drift high-pass's loss at 1 Hz (0.8 % of 1 mm).
# Without --sensor the phase lead of the chain (23 degrees at 1 Hz) costs 30 % of the RMS.
source "$(dirname "$0")/lib.sh"
D="$RTW_TEST_DATA/dsp"
check rtw-convert --from raw --format f32 --channels 1 --rate 100 --units 'm/s^2' \
  -i "$D/sensor_in.f32" -o in.rtw

# sines FILTERED: the sum of sines at the stream's 10 000 samples, through the drift high-pass if
# FILTERED is 1.
sines() {
  awk -v hp="$1" -v n=10000 '{ f[NR] = $1; a[NR] = $2; p[NR] = $3; k = NR }
    END { print "want"
      for (i = 0; i < n; i++) { t = i / 100; s = 0
        for (j = 1; j <= k; j++) { r4 = (f[j] / 0.25) ^ 4; h = hp ? (r4 / (1 + r4)) ^ 2 : 1
          s += h * a[j] * sin(2 * 3.141592653589793 * f[j] * t + p[j]) }
        printf "%.12g\n", s } }' "$D/sensor_sines.txt"
}
sines 1 >filtered.csv
sines 0 >truth.csv
# error OUT WANT: "max rms" of OUT's displacement - WANT over 15..85 s.
error() {
  rtw-convert --to csv -i "$1" >out.csv || die "rtw-convert $1"
  paste -d, out.csv "$2" | awk -F, 'NR > 1 { t = (NR - 2) / 100
    if (t >= 15 && t < 85) { e = $2 - $NF; s += e * e; n++; if (e < 0) e = -e; if (e > m) m = e } }
    END { printf "%.3g %.3g\n", m, sqrt(s / n) }'
}
below() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b) }' || die "$3: $1 not below $2"; }

check rtw-integrate --times 2 --sensor "$D/sensor.txt" -i in.rtw -o d.rtw
read -r max rms <<<"$(error d.rtw filtered.csv)"
below "$max" 1e-8 "--sensor against the filtered sines"
read -r max rms <<<"$(error d.rtw truth.csv)"
below "$max" 1.2e-5 "--sensor against the truth"
rtw-info d.rtw | grep -q '^  integrate_sensor: highpass=0.3183098861837907,0.1Hz gain=1' ||
  die "the header lacks the sensor: $(rtw-info d.rtw)"
# The corners on the command line: the same bytes.
check rtw-integrate --times 2 --sensor-highpass 0.3183098861837907 --sensor-highpass 0.1 \
  -i in.rtw -o d1.rtw
rtw-compare d.rtw d1.rtw --channel ch0_displacement --json | grep -q '"max_abs_error": 0,' ||
  die "--sensor-highpass differs from --sensor"
# Without the sensor: the chain's phase lead stays in the estimate.
check rtw-integrate --times 2 -i in.rtw -o d0.rtw
read -r max rms <<<"$(error d0.rtw truth.csv)"
below 3e-4 "$rms" "the error without --sensor"

# Bad sensors: the file named on one line (exit 1), bad corners and combinations (exit 2).
printf 'highpass: 0.3 -1\n' >bad.txt
fails 1 '^rtw-integrate: error: bad.txt: line 1: highpass' rtw-integrate --sensor bad.txt -i in.rtw -o out.rtw
no_file out.rtw
fails 1 'missing.txt: cannot open' rtw-integrate --sensor missing.txt -i in.rtw -o out.rtw
no_file out.rtw
fails 2 '--sensor-highpass must be a number > 0' rtw-integrate --sensor-highpass 0 -i in.rtw -o out.rtw
fails 2 '--sensor-highpass must be a number > 0' rtw-integrate --sensor-highpass x -i in.rtw -o out.rtw
fails 2 '--sensor needs --method spectral' \
  rtw-integrate --method trapezoid --sensor "$D/sensor.txt" -i in.rtw -o out.rtw
fails 2 'not both' rtw-integrate --sensor "$D/sensor.txt" --sensor-highpass 1 -i in.rtw -o out.rtw
fails 2 'not with --differentiate' rtw-integrate --differentiate --sensor-highpass 1 -i in.rtw -o out.rtw
no_file out.rtw
