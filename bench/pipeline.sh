#!/usr/bin/env bash
# Throughput and peak memory of the pipeline's streaming stages on an hour-long two-axle-box
# recording: the README pipeline and data/steps.mk stage by stage, each from a file
# to a file (so that each time is its own): its real-time factor (recording duration / wall
# time, and / CPU time, user + system) and its peak resident memory (GNU time's %M).
# INPUT: a time-domain recording with aba_left, aba_right and position at 20 625 Hz (e.g.
# rtw-synth's long journey); default: one hour made by tools/dev/long_recording.py. Not timed:
# rtw-align without references, rtw-roughness (bench/defects.sh times rtw-defects alone).
# REFERENCE...: the surveyed segments' trolley references (rtw-synth --line: DIR/reference_*.rtw);
# with them rtw-align is timed too, on the pre-processed recording.
# Usage: bench/pipeline.sh [BUILD_DIR] [INPUT [REFERENCE...]]   (temporary files in $TMPDIR, 6 GB)
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "${1:-build}/tools" && pwd)
export PATH="$bin:$PATH"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
input=${2:-}
references=()
for r in "${@:3}"; do references+=(--reference "$r"); done
if [ -z "$input" ]; then
  input=$tmp/journey.rtw
  python3 "$src/tools/dev/long_recording.py" 3600 20625 "$input"
fi
duration=$(rtw-info "$input" | sed -n 's/.*frames [0-9]*, duration \([0-9.e+]*\) s$/\1/p')
[ -n "$duration" ] || { echo "bench/pipeline.sh: $input: not a time-domain stream" >&2; exit 1; }
echo "input: $input, $duration s; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-34s %9s %9s %10s %10s %9s\n' stage 'wall s' 'CPU s' 'x real' 'x CPU' 'peak MB'
# stage NAME OUT CMD...: runs CMD with standard output to OUT and prints its figures.
stage() {
  local name=$1 out=$2
  shift 2
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/t" "$@" >"$out"
  read -r wall user sys kb <"$tmp/t"
  awk -v n="$name" -v w="$wall" -v u="$user" -v s="$sys" -v k="$kb" -v d="$duration" 'BEGIN {
    c = u + s; printf "%-34s %9.1f %9.1f %10.0f %10.0f %9.0f\n", n, w, c,
      d / (w > 0 ? w : 0.01), d / (c > 0 ? c : 0.01), k / 1024 }'
}
M="$src/data/models/default.rtwm"
rtw-qcar params --example >"$tmp/car.params"
python3 "$src/tools/dev/long_recording.py" 300 2667 "$tmp/fit.rtw"
rtw-wiener fit --train "$tmp/fit.rtw" --input aba_left --target aba_right -o "$tmp/w.resp"
stage 'rtw-filter --bandpass 1 1000' "$tmp/f.rtw" \
  rtw-filter --bandpass 1 1000 --channel aba_left --channel aba_right -i "$input"
stage 'rtw-resample --rate 2667' "$tmp/p.rtw" rtw-resample --rate 2667 -i "$tmp/f.rtw"
rm "$tmp/f.rtw"
if [ ${#references[@]} -gt 0 ]; then
  stage "rtw-align ($(($# - 2)) segments)" /dev/null \
    rtw-align "${references[@]}" --bandpass 1 1000 --sleepers 0.6 --report "$tmp/align.json" -i "$tmp/p.rtw"
fi
stage 'rtw-resample --to-space' "$tmp/s.rtw" rtw-resample --to-space --position position -i "$input"
stage 'rtw-resample --to-time (20 625 Hz)' /dev/null \
  rtw-resample --to-time --position position --reference "$input" --fill 0 -i "$tmp/s.rtw"
rm "$tmp/s.rtw"
stage 'rtw-info' /dev/null rtw-info "$input"
# rtw-plot draws three series of the recording (data/Makefile's figures), reducing them as it
# reads: from the file (on the pixel columns) and from standard input (on the grid of bins).
stage 'rtw-plot (3 series, file)' /dev/null rtw-plot -o "$tmp/fig.png" "$input:aba_left:left" \
  "$input:aba_right:right" --panel "$input:position"
stage 'rtw-plot (3 series, stdin)' /dev/null sh -c 'rtw-plot -o "$1" -:aba_left:left \
  -:aba_right:right --panel -:position < "$2"' sh "$tmp/fig.png" "$input"
stage 'rtw-integrate --times 2' "$tmp/e.rtw" \
  rtw-integrate --times 2 --channel aba_left --name profile -i "$tmp/p.rtw"
stage 'rtw-qcar invert --method exact' /dev/null \
  rtw-qcar invert --params "$tmp/car.params" --method exact --channel aba_left -i "$tmp/p.rtw"
stage 'rtw-qcar smooth' /dev/null \
  rtw-qcar smooth --params "$tmp/car.params" --channel aba_left -i "$tmp/p.rtw"
stage 'rtw-wiener apply' /dev/null \
  rtw-wiener apply --response "$tmp/w.resp" --channel aba_left --name profile -i "$tmp/p.rtw"
stage 'rtw-cnn --both' /dev/null rtw-cnn --model "$M" --both --channel aba_left -i "$tmp/p.rtw"
stage 'rtw-compare' /dev/null \
  rtw-compare "$tmp/e.rtw" "$tmp/p.rtw" --channels profile aba_left --within "$tmp/p.rtw" --json
stage 'rtw-defects (both rails)' /dev/null rtw-defects "$tmp/p.rtw"
stage 'rtw-convert --to csv' /dev/null rtw-convert --to csv --axis time -i "$tmp/p.rtw"
echo "(stages after rtw-resample --rate read its 2 667 Hz output; x real and x CPU: the" \
  "recording's duration over the wall time and over the CPU time)"
