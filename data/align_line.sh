#!/usr/bin/env bash
# The README's chain up to rtw-align, with every surveyed segment's reference, on an rtw-synth
# --line data set, then each pass's accuracy against its passage truth
# (data/align_line_accuracy.py). The rtw programs must be on PATH.
#
# Usage: data/align_line.sh [--filter-position] [--check "OPTS"] SYNTH_DIR OUT_DIR
#            [rtw-align options...]
#   --filter-position  resample the position channel through the anti-alias filter as
#                      rtw-resample --rate did before it interpolated positions (the channel is
#                      renamed around rtw-resample, so that it is filtered like the others)
#   --check "OPTS"     bounds for align_line_accuracy.py (--max-position-rms-mm X ...): exit 1
#                      if a pass breaks one
# Writes OUT_DIR/pre.rtw, aligned.rtw, align.json, accuracy.json; prints the table.
#   e.g. rtw-synth --out line8 --line 8 && data/align_line.sh line8 out8
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export PYTHONPATH="$here/../python${PYTHONPATH:+:$PYTHONPATH}"
filter_position=0 check=""
while [ $# -gt 0 ]; do
  case $1 in
    --filter-position) filter_position=1; shift ;;
    --check) check=$2; shift 2 ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || { sed -n 6,13p "$0" >&2; exit 2; }
synth=$1 out=$2
shift 2
mkdir -p "$out"
# Renames a channel in a stream's header (stdin to stdout), the samples copied as they are.
rename() {
  /usr/bin/python3 -c '
import shutil, sys
src, dst = sys.argv[1], sys.argv[2]
i, o = sys.stdin.buffer, sys.stdout.buffer
while True:
    line = i.readline()
    if line.startswith(b"names:"):
        line = b"names: " + b" ".join(dst.encode() if n == src.encode() else n
                                      for n in line[6:].split()) + b"\n"
    o.write(line)
    if line == b"\n":
        break
shutil.copyfileobj(i, o, 1 << 22)' "$1" "$2"
}
filter() { rtw-filter --bandpass 1 1000 --channel aba_left --channel aba_right -i "$synth/journey_01.rtw"; }
if [ $filter_position = 1 ]; then
  filter | rename position position_filtered | rtw-resample --rate 2667 \
    | rename position_filtered position >"$out/pre.rtw"
else
  filter | rtw-resample --rate 2667 -o "$out/pre.rtw"
fi
refs=()
for r in "$synth"/reference_*.rtw; do refs+=(--reference "$r"); done
rtw-align "${refs[@]}" --report "$out/align.json" "$@" -i "$out/pre.rtw" -o "$out/aligned.rtw"
# shellcheck disable=SC2086
/usr/bin/python3 "$here/align_line_accuracy.py" --synth "$synth" --aligned "$out/aligned.rtw" \
  --report "$out/align.json" --json "$out/accuracy.json" $check
