#!/usr/bin/env bash
# Seconds rtw-synth takes to generate the default data set (18 journeys, 100 m, 20 625 Hz), or
# with --line KM the long journey; the real-time factor is the seconds of journeys recorded
# (manifest.csv's durations) per second of wall time.
# Usage: bench/synth.sh [BUILD_DIR] [extra rtw-synth options...]   e.g. bench/synth.sh build --threads 2
#        bench/synth.sh build --line 21.3 --threads 2      # the hour-long journey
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
echo "journey_01_bytes $(stat -c %s "$work/ds/journey_01.rtw")"
journeys_s=$(awk -F, 'NR > 1 { s += $7 } END { print s }' "$work/ds/manifest.csv")
echo "journeys_s $journeys_s"
echo "real_time_factor $(echo "scale=2; $journeys_s / ($end - $start)" | bc)"
echo "load_average $(cut -d' ' -f1-3 /proc/loadavg)"
