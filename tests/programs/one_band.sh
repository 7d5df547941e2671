# One band end to end: a multi-sine sweep, 2 to 500 Hz, through the chains a user
# runs, against the exact response. Double integration as
#   rtw-filter --bandpass 1 1000 | rtw-integrate --times 2      (rtw-integrate's defaults)
# must have the band's gain and phase times the exact double integral -1/w^2; the quarter-car
# inverse on ABA simulated with its own parameters and band-passed must give back the
# band-passed profile. Tolerance: 0.1 dB and 1 degree at every tone.
source "$RTW_SOURCE/tests/programs/lib.sh"
R=2667
F="2 3 5 10 20 50 100 200 300 500"
# 40 s of the sum of the tones (phases k); integer frequencies, so over the middle 20 s the
# tones are orthogonal and each complex amplitude is one projection.
multisine() {
  awk -v R=$R -v F="$F" -v A="$1" -v name="$2" 'BEGIN { pi = atan2(0, -1); n = split(F, f, " ")
    print name
    for (i = 0; i < 40 * R; i++) { t = i / R; s = 0
      for (k = 1; k <= n; k++) s += A * sin(2 * pi * f[k] * t + k)
      printf "%.17g\n", s } }'
}
# response CSV A B P: the complex ratio of column B to column A at each tone over the middle
# 20 s, divided by (1 / (i w))^P; fails if any gain is off by more than 0.1 dB or any phase by
# more than 1 degree. Prints the tones.
response() {
  awk -v R=$R -v F="$F" -v lo=$((10 * R)) -v hi=$((30 * R)) -v A=$2 -v B=$3 -v P=$4 '
  BEGIN { FS = ","; pi = atan2(0, -1); n = split(F, f, " ") }
  NR > 1 { i = NR - 2; if (i >= lo && i < hi) { t = i / R
    for (k = 1; k <= n; k++) { w = 2 * pi * f[k] * t; c = cos(w); s = sin(w)
      ar[k] += $A * c; ai[k] -= $A * s; br[k] += $B * c; bi[k] -= $B * s } } }
  END { bad = 0
    for (k = 1; k <= n; k++) {
      den = ar[k] * ar[k] + ai[k] * ai[k]
      rr = (br[k] * ar[k] + bi[k] * ai[k]) / den; ri = (bi[k] * ar[k] - br[k] * ai[k]) / den
      w = 2 * pi * f[k]
      if (P == 2) { er = -1 / (w * w); ei = 0 } else { er = 1; ei = 0 }
      d2 = er * er + ei * ei; qr = (rr * er + ri * ei) / d2; qi = (ri * er - rr * ei) / d2
      g = 10 * log(qr * qr + qi * qi) / log(10); p = atan2(qi, qr) * 180 / pi
      printf "%g Hz: %.4f dB %.4f deg\n", f[k], g, p
      if (g > 0.1 || g < -0.1 || p > 1 || p < -1) bad = 1 }
    exit bad }' "$1"
}

multisine 1 aba >a.csv
check rtw-convert --from csv --rate $R --units 'm/s^2' -i a.csv -o a.rtw
check rtw-filter --bandpass 1 1000 -i a.rtw -o band.rtw
check rtw-integrate --times 2 -i band.rtw -o d.rtw
check rtw-convert --to csv -i d.rtw -o d.csv
response d.csv 1 2 2 >dint.txt || die "double integration is not the band times -1/w^2: $(cat dint.txt)"
# The same check fails for the trapezoidal rule with its 1 Hz high-pass (-1 dB at 2 Hz, -2.2 dB
# at 500 Hz): the test can tell.
check rtw-integrate --times 2 --method trapezoid -i band.rtw -o t.rtw
check rtw-convert --to csv -i t.rtw -o t.csv
response t.csv 1 2 2 >trap.txt && die "the trapezoidal rule passed the sweep: $(cat trap.txt)"

multisine 1e-4 profile >u.csv
check rtw-qcar params --example -o p.txt
check rtw-convert --from csv --rate $R --units m -i u.csv -o u.rtw
check rtw-qcar simulate --params p.txt --method exact -i u.rtw -o ua.rtw
check rtw-filter --bandpass 1 1000 -i ua.rtw -o uab.rtw  # both channels: the band-passed truth
check rtw-qcar invert --params p.txt --method exact --channel aba --name inverted -i uab.rtw -o inv.rtw
check rtw-convert --to csv -i inv.rtw -o inv.csv
response inv.csv 1 3 0 >qcar.txt || die "the quarter-car inverse is not the band: $(cat qcar.txt)"
exit 0
