#!/usr/bin/env bash
# rtw-defects on a long recording (an hour): its real-time factor (the recording's duration over
# the wall time, and over the CPU time, user + system) and its peak resident memory (GNU time's
# %M), both rails searched. INPUT: a time-domain journey with aba_left and aba_right (and
# position, speed); default: SECONDS (1200) of tools/dev/long_recording.py at 2 667 Hz, the rate
# of the pipeline's rtw-defects (after rtw-resample --rate 2667).
# Usage: bench/defects.sh [BUILD_DIR] [SECONDS | INPUT]   (temporary files in $TMPDIR)
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "${1:-build}/tools" && pwd)
export PATH="$bin:$PATH"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
arg=${2:-1200}
if [ -f "$arg" ]; then
  input=$arg
else
  input=$tmp/journey.rtw
  python3 "$src/tools/dev/long_recording.py" "$arg" 2667 "$input"
fi
duration=$(rtw-info "$input" | sed -n 's/.*frames [0-9]*, duration \([0-9.e+]*\) s$/\1/p')
[ -n "$duration" ] || { echo "bench/defects.sh: $input: not a time-domain stream" >&2; exit 1; }
echo "input: $input, $duration s; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-24s %9s %9s %10s %10s %9s\n' route 'wall s' 'CPU s' 'x real' 'x CPU' 'peak MB'
run() {
  local name=$1
  shift
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/t" "$@" >"$tmp/$name.csv"
  read -r wall user sys kb <"$tmp/t"
  awk -v n="$name" -v w="$wall" -v u="$user" -v s="$sys" -v k="$kb" -v d="$duration" 'BEGIN {
    c = u + s; printf "%-24s %9.1f %9.1f %10.0f %10.0f %9.0f\n", n, w, c,
      d / (w > 0 ? w : 0.01), d / (c > 0 ? c : 0.01), k / 1024 }'
}
run rtw-defects rtw-defects "$input"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
