#!/usr/bin/env bash
# Seconds rtw-synth takes to generate the default data set (18 journeys, 100 m, 20 625 Hz).
# Usage: bench/synth.sh [BUILD_DIR] [extra rtw-synth options...]   e.g. bench/synth.sh build --threads 2
set -euo pipefail
build=${1:-build}
shift || true
bin="$build/tools/rtw-synth"
[ -x "$bin" ] || { echo "bench/synth.sh: $bin not built" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$(date +%s.%N)
/usr/bin/time -f "cpu_user_s %U cpu_sys_s %S max_rss_kb %M" "$bin" --out "$work/ds" "$@" 2>"$work/time"
end=$(date +%s.%N)
echo "rtw-synth --out DIR $*"
echo "wall_s $(echo "$end - $start" | bc)"
cat "$work/time"
echo "data_set_bytes $(du -sb "$work/ds" | cut -f1)"
echo "load_average $(cut -d' ' -f1-3 /proc/loadavg)"
