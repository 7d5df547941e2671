#!/usr/bin/env bash
# rtw-map's throughput and peak memory on the study's own passes: the CNN's estimates of a demo
# run's test journeys (OUT/demo/trust/cnn, written by `make -C data demo`), fused 1, 2, 4 and
# all at a time, each from files to a file: wall and CPU time, the passes' recorded duration
# over the wall time (x real) and the peak resident memory (GNU time's %M).
# Usage: bench/map.sh [BUILD_DIR] OUT   (OUT: the demo run's output folder, make's OUT)
set -euo pipefail
bin=$(cd "${1:-build}/tools" && pwd)
out=${2:?usage: bench/map.sh [BUILD_DIR] OUT}
export PATH="$bin:$PATH"
passes=("$out"/demo/trust/cnn/*.rtw)
[ -e "${passes[0]}" ] || { echo "bench/map.sh: no passes in $out/demo/trust/cnn (make -C data demo)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "$(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-8s %12s %9s %9s %9s %9s\n' passes 'recorded s' 'wall s' 'CPU s' 'x real' 'peak MB'
for n in 1 2 4 ${#passes[@]}; do
  set -- "${passes[@]:0:$n}"
  duration=0
  for p in "$@"; do
    d=$(rtw-info "$p" | sed -n 's/.*frames [0-9]*, duration \([0-9.e+]*\) s$/\1/p')
    duration=$(awk -v a="$duration" -v b="$d" 'BEGIN { print a + b }')
  done
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/t" rtw-map "$@" -o "$tmp/map.rtw"
  read -r wall user sys kb <"$tmp/t"
  awk -v n="$n" -v d="$duration" -v w="$wall" -v u="$user" -v s="$sys" -v k="$kb" 'BEGIN {
    printf "%-8d %12.1f %9.2f %9.2f %9.0f %9.0f\n", n, d, w, u + s, d / (w > 0 ? w : 0.01), k / 1024 }'
done
