# Bounded memory along the pipeline: every streaming stage of the README's pipeline
# and of data/steps.mk runs on a two-axle-box recording of rtw-synth's shape (aba_left, aba_right,
# position, speed; tools/dev/long_recording.py) at two lengths, with a peak resident memory that
# does not grow with the length: ratio < 1.2, where a stage holding whole signals would need the
# ratio of the lengths (2 or more). The stages before the resampling run at 20 625 Hz, those
# after it at 2 667 Hz (as in the pipeline; the recording made at that rate directly).
# Each stage is measured at two lengths past its fill-up: the zero-phase block filters gather
# one batch (four blocks per channel in the SIMD lanes of each thread, each four times the span
# over which the band edge settles to 1e-17) before their first output, so their peak grows
# until the recording is a few batches long and is flat after: rtw-filter (1 Hz edge at
# 20 625 Hz: 0.46 GB at 2 min, 0.66 GB at 10 and 20) at 10 and 20 minutes, rtw-integrate and
# rtw-qcar invert (0.25 Hz drift high-pass at 2 667 Hz) at 20 and 40; the others at 2 and 10.
# rtw-qcar simulate and invert with CVODE: tests/programs/qcar_memory.sh. Not here: rtw-align,
# rtw-defects, rtw-roughness and rtw-synth (their own *_memory.sh).
source "$(dirname "$0")/lib.sh"

gen() { python3 "$RTW_SOURCE/tools/dev/long_recording.py" "$1" "$2" "$3" || die "generator"; }
declare -A kb
# peak NAME LEN CMD...: runs CMD (output discarded) and records its peak resident set in KB.
peak() {
  local name=$1 len=$2
  shift 2
  /usr/bin/time -f %M -o peak.txt "$@" >/dev/null 2>err.txt ||
    die "$name ($len min): $* failed: $(cat err.txt)"
  kb[$name,$len]=$(tail -1 peak.txt)
}
check rtw-qcar params --example -o car.params
M="$RTW_SOURCE/data/models/default.rtwm"

for len in 2 10; do
  gen $((len * 60)) 20625 j.rtw
  peak resample_rate $len rtw-resample --rate 2667 -i j.rtw
  peak to_space $len rtw-resample --to-space --position position -i j.rtw
  peak info $len rtw-info j.rtw
  rm j.rtw
  gen $((len * 60)) 2667 p.rtw
  peak wiener_fit $len rtw-wiener fit --train p.rtw --input aba_left --target aba_right -o w$len.resp
  [ $len = 2 ] && mv w2.resp w.resp
  check rtw-resample --to-space --position position -i p.rtw -o s.rtw
  peak to_time $len rtw-resample --to-time --position position --reference p.rtw --fill 0 -i s.rtw
  check rtw-integrate --times 2 --channel aba_left --name profile -i p.rtw -o e.rtw
  peak qcar_fit $len rtw-qcar fit -i e.rtw --u profile --a aba_left --quiet --fit-span 20
  peak qcar_simulate $len rtw-qcar simulate --params car.params --method exact --channel profile -i e.rtw
  peak wiener_apply $len rtw-wiener apply --response w.resp --channel aba_left --name profile -i p.rtw
  peak cnn $len rtw-cnn --model "$M" --both --channel aba_left -i p.rtw
  peak compare $len rtw-compare e.rtw p.rtw --channels profile aba_left --within p.rtw --json
  peak convert $len rtw-convert --to csv --axis time -i p.rtw
  rm p.rtw e.rtw s.rtw
done
for len in 20 40; do
  gen $((len * 60)) 2667 p.rtw
  peak integrate $len rtw-integrate --times 2 --channel aba_left --name profile -i p.rtw
  peak qcar_invert $len rtw-qcar invert --params car.params --method exact --channel aba_left -i p.rtw
  rm p.rtw
done
for len in 10 20; do
  gen $((len * 60)) 20625 j.rtw
  peak filter $len rtw-filter --bandpass 1 1000 --channel aba_left --channel aba_right -i j.rtw
  rm j.rtw
done

bad=""
for name in filter resample_rate to_space to_time integrate qcar_invert qcar_fit qcar_simulate \
  wiener_fit wiener_apply cnn compare info convert; do
  case $name in
    filter) a=10 b=20 ;;
    integrate | qcar_invert) a=20 b=40 ;;
    *) a=2 b=10 ;;
  esac
  s=${kb[$name,$a]} l=${kb[$name,$b]}
  ratio=$(awk -v s="$s" -v l="$l" 'BEGIN { printf "%.2f", l / s }')
  printf '%-14s %3s min %8s KB  %3s min %8s KB  ratio %s\n' "$name" $a "$s" $b "$l" "$ratio"
  awk -v r="$ratio" 'BEGIN { exit !(r < 1.2) }' || bad="$bad $name"
done
[ -z "$bad" ] || die "peak memory grows with the length:$bad"
