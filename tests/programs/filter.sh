# rtw-filter against SciPy's sosfiltfilt / sosfilt, pass-through, and every bad input.
source "$RTW_SOURCE/tests/programs/dsp_lib.sh"

# The paper's band-pass, zero-phase with SciPy's default odd padding; position untouched.
# in.rtw is 0.375 s (the SciPy goldens), shorter than a 1 Hz period: --allow-short.
check rtw-filter --allow-short --bandpass 1 1000 -i in.rtw -o bp.rtw
close prog_filter bp.rtw aba 1e-9 2667
rtw-compare bp.rtw in.rtw --channel position --json | grep -q '"max_abs_error": 0,' ||
  die "the position channel was changed"
rtw-info bp.rtw | grep -q 'history: rtw-filter --allow-short --bandpass 1 1000' || die "no history line"
# Pad options, causal, stdin/stdout, the channel chosen by index.
check rtw-filter --allow-short --bandpass 1 1000 --pad even --padlen 40 --channel aba -i in.rtw -o even.rtw
close prog_filter_even even.rtw aba 1e-9 2667
rtw-filter --lowpass 300 --order 4 --causal --channel 0 <in.rtw >causal.rtw || die "causal"
close prog_filter_causal causal.rtw aba 1e-9 2667
# Threads and blocks do not change the result: 1 thread gives the same bytes as 2.
check rtw-filter --allow-short --bandpass 1 1000 --threads 1 -i in.rtw -o t1.rtw
check rtw-filter --allow-short --bandpass 1 1000 --threads 2 -i in.rtw -o t2.rtw
cmp -s <(rtw-convert --to raw -i t1.rtw) <(rtw-convert --to raw -i t2.rtw) || die "threads differ"

# Bad usage: exit 2, no output file.
fails 2 'Nyquist' rtw-filter --lowpass 1400 -i in.rtw -o out.rtw
no_file out.rtw
fails 2 'Nyquist' rtw-filter --bandpass 10 1333.5 -i in.rtw -o out.rtw
fails 2 'LO < HI' rtw-filter --bandpass 100 10 -i in.rtw -o out.rtw
fails 2 'LO < HI' rtw-filter --bandstop 50 50 -i in.rtw -o out.rtw
fails 2 'order must be 1..20' rtw-filter --lowpass 10 --order 0 -i in.rtw
fails 2 'order must be 1..20' rtw-filter --lowpass 10 --order 21 -i in.rtw
fails 2 'give one of' rtw-filter -i in.rtw
fails 2 'give one of' rtw-filter --lowpass 10 --highpass 1 -i in.rtw
fails 2 'above 0' rtw-filter --highpass -3 -i in.rtw
fails 2 '--pad must be' rtw-filter --lowpass 10 --pad mirror -i in.rtw
no_file out.rtw

# Bad data: exit 1, no half output file.
printf 'aba,position\n1,0\n2,1\nnan,2\n4,3\n' >nan.csv
check rtw-convert --from csv --rate 100 -i nan.csv -o nan.rtw
fails 1 'nan.rtw.*(NaN|nan|non-finite|finite)' rtw-filter --lowpass 10 -i nan.rtw -o out.rtw
no_file out.rtw
awk 'NR <= 16' "$D/prog_in.csv" >short.csv  # 15 frames: not longer than the pad length 15
check rtw-convert --from csv --rate 2667 -i short.csv -o short.rtw
# A band-stop has no low edge: only its padding (15 samples, like the band-pass's) must fit.
fails 1 'short.rtw: .*15 samples.*pad length 15 .*--padlen' rtw-filter --bandstop 1 1000 -i short.rtw -o out.rtw
no_file out.rtw
check rtw-filter --bandstop 1 1000 --padlen 5 -i short.rtw -o out.rtw  # shorter padding works
[ "$(frames out.rtw)" = 15 ] || die "padlen 5: frames"
rm out.rtw
# A band-pass needs one period of its low edge (tests/programs/short_records.sh).
fails 1 'short.rtw: the record, 0.005624 s \(15 samples\), is shorter than the 1 s \(2667 samples\) it needs' \
  rtw-filter --bandpass 1 1000 --padlen 5 -i short.rtw -o out.rtw
no_file out.rtw
fails 1 "no channel 'nosuch'|nosuch" rtw-filter --lowpass 10 --channel nosuch -i in.rtw -o out.rtw
no_file out.rtw
# Trust companions pass through by default (a validity and an SD are not signals to filter); named
# with --channel, one is filtered like any channel.
rtw-convert --to csv -i in.rtw |
  awk -F, 'NR == 1 { print $0 ",aba_valid,aba_sd"; next } { print $0 "," (NR % 7 > 0) "," (NR % 2 ? 0.5 : 0.75) }' |
  rtw-convert --from csv --rate 2667 > comp.rtw
check rtw-filter --lowpass 100 -i comp.rtw -o compf.rtw
rtw-convert --to csv -i compf.rtw | awk -F, 'NR > 1 && ($(NF - 1) != (NR % 7 > 0) || $NF != (NR % 2 ? 0.5 : 0.75)) { exit 1 }' ||
  die "companions were filtered by default"
check rtw-filter --lowpass 100 --channel aba_sd -i comp.rtw -o compsd.rtw
rtw-convert --to csv -i compsd.rtw | awk -F, 'NR > 1 && $NF != 0.5 && $NF != 0.75 { n++ } END { exit n == 0 }' ||
  die "--channel aba_sd was not filtered"
exit 0
