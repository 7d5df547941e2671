# rtw-resample against SciPy's resample_poly and numpy.interp, and every bad input.
source "$RTW_SOURCE/tests/programs/dsp_lib.sh"

check rtw-resample --rate 500 -i in.rtw -o r.rtw
close prog_resample r.rtw aba 1e-9 500
rtw-info r.rtw | grep -q 'rate: 500$' || die "rate key"
rtw-info r.rtw | grep -q 'start: 0$' || die "start key"
rtw-info r.rtw | grep -q 'units: m/s^2 m' || die "units"

# Time -> space on the 2 mm grid: position becomes the axis.
check rtw-resample --to-space --position position -i in.rtw -o s.rtw
close prog_space s.rtw aba 1e-9 500 space 100
rtw-info s.rtw | grep -q 'domain: space' || die "domain"
rtw-info s.rtw | grep -q 'names: aba$' || die "position channel not dropped"
# Decreasing direction: the same journey driven backwards gives the same grid and values.
rtw-convert --to csv -i in.rtw | awk -F, 'NR == 1 { print; next } { l[NR] = $0 }
  END { for (i = NR; i > 1; i--) print l[i] }' >rev.csv
check rtw-convert --from csv --rate 2667 -i rev.csv -o rev.rtw
check rtw-resample --to-space --position position -i rev.rtw -o srev.rtw
close prog_space srev.rtw aba 1e-9 500 space 100
# And back at the positions of every input frame (the last lies beyond the last grid point).
fails 1 "frame 999 is outside" rtw-resample --to-time --position position --reference in.rtw -i s.rtw
check rtw-resample --to-time --position position --reference in.rtw --fill 0 -i s.rtw -o back.rtw
[ "$(frames back.rtw)" = 1000 ] || die "to-time frames"
rtw-info back.rtw | grep -q 'rate: 2667$' || die "to-time rate"
check rtw-resample --to-space --position position --interp cubic -i in.rtw -o sc.rtw
[ "$(frames sc.rtw)" = 380 ] || die "cubic frames"

# Bad usage.
fails 2 'up or down factor above 100000' rtw-resample --rate 1234.5678 -i in.rtw -o out.rtw
no_file out.rtw
fails 2 'exactly one of' rtw-resample -i in.rtw
fails 2 'exactly one of' rtw-resample --rate 500 --to-space --position position -i in.rtw
fails 2 'need --position' rtw-resample --to-space -i in.rtw
fails 2 '--interp must be' rtw-resample --to-space --position position --interp spline -i in.rtw
fails 2 'needs --reference' rtw-resample --to-time --position position -i s.rtw
# Bad data: exit 1, no half output file.
fails 1 'already in the space domain' rtw-resample --to-space --position aba -i s.rtw -o out.rtw
no_file out.rtw
fails 1 "in.rtw: .*nosuch" rtw-resample --to-space --position nosuch -i in.rtw -o out.rtw
no_file out.rtw
printf 'aba,position\n1,0\n2,0.004\n3,0.004\n4,0.002\n5,0.008\n' >back.csv
check rtw-convert --from csv --rate 100 -i back.csv -o goback.rtw
fails 1 'goback.rtw: position is not monotone: sample 3 ' \
  rtw-resample --to-space --position position -i goback.rtw -o out.rtw
no_file out.rtw
check rtw-resample --to-space --position position --drop-reversals -i goback.rtw -o out.rtw
[ "$(frames out.rtw)" = 5 ] || die "drop-reversals frames"  # 0, 2, 4, 6, 8 mm
rm out.rtw
printf 'aba,position\n1,0\nnan,0.004\n' >nan.csv
check rtw-convert --from csv --rate 100 -i nan.csv -o nan.rtw
fails 1 'nan.rtw' rtw-resample --rate 50 -i nan.rtw -o out.rtw
no_file out.rtw
fails 1 'outside the space-domain stream' \
  rtw-resample --to-time --position position --reference goback.rtw -i s.rtw -o out.rtw
no_file out.rtw
exit 0
