#!/bin/bash
# Whole-command speed of rtw-filter and rtw-resample on 10 million samples (one channel, f64,
# 20 625 Hz) against SciPy (/usr/bin/python3: sosfiltfilt, resample_poly on the same samples
# read from and written to raw files) and against `cat` moving the same bytes through a pipe.
# Prints the best of N runs (default 3) and the ratios measured in this run.
# Usage: bench/dsp_vs_scipy.sh [BUILD_DIR] [RUNS]
set -eu
BUILD=${1:-build}
RUNS=${2:-3}
BIN=$(cd "$BUILD/tools" && pwd)
PY=/usr/bin/python3
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
N=10000000

$PY -c "
import numpy as np
rng = np.random.default_rng(1)
t = np.arange($N) / 20625.0
(rng.standard_normal($N) + np.sin(2 * np.pi * 50 * t)).tofile('$W/x.raw')"
"$BIN/rtw-convert" --from raw --format f64 --channels 1 --rate 20625 -i "$W/x.raw" -o "$W/x.rtw"

best() {  # best wall time in seconds of RUNS runs of the shell command $1
  local b=
  for _ in $(seq "$RUNS"); do
    local s e
    s=$(date +%s.%N)
    bash -c "$1"
    e=$(date +%s.%N)
    b=$(echo "$s $e ${b:-1e9}" | awk '{ d = $2 - $1; print (d < $3 ? d : $3) }')
  done
  echo "$b"
}

cat_t=$(best "cat '$W/x.rtw' | cat > '$W/o.rtw'")
filt_t=$(best "cat '$W/x.rtw' | '$BIN/rtw-filter' --bandpass 1 1000 > '$W/o.rtw'")
scipy_filt_t=$(best "$PY -c \"
import numpy as np, scipy.signal as s
x = np.fromfile('$W/x.raw')
sos = s.butter(2, [1, 1000], 'bandpass', fs=20625, output='sos')
s.sosfiltfilt(sos, x).tofile('$W/o.raw')\"")
res_t=$(best "cat '$W/x.rtw' | '$BIN/rtw-resample' --rate 2667 > '$W/o.rtw'")
scipy_res_t=$(best "$PY -c \"
import numpy as np, scipy.signal as s
x = np.fromfile('$W/x.raw')
s.resample_poly(x, 889, 6875).tofile('$W/o.raw')\"")

# Agreement of the outputs in this run (max abs difference / peak).
"$BIN/rtw-filter" --bandpass 1 1000 -i "$W/x.rtw" | "$BIN/rtw-convert" --to raw -o "$W/f.raw"
$PY -c "
import numpy as np, scipy.signal as s
x = np.fromfile('$W/x.raw'); y = np.fromfile('$W/f.raw')
w = s.sosfiltfilt(s.butter(2, [1, 1000], 'bandpass', fs=20625, output='sos'), x)
print('rtw-filter vs sosfiltfilt: max |diff| / peak = %.3g' % (abs(y - w).max() / abs(w).max()))"

awk -v n=$N -v c="$cat_t" -v f="$filt_t" -v sf="$scipy_filt_t" -v r="$res_t" -v sr="$scipy_res_t" 'BEGIN {
  printf "%-38s %8s %14s\n", "command (10M samples, 80 MB)", "s", "samples/s"
  printf "%-38s %8.3f %14.3g\n", "cat | cat", c, n / c
  printf "%-38s %8.3f %14.3g\n", "cat | rtw-filter --bandpass 1 1000", f, n / f
  printf "%-38s %8.3f %14.3g\n", "python3 sosfiltfilt", sf, n / sf
  printf "%-38s %8.3f %14.3g\n", "cat | rtw-resample --rate 2667", r, n / r
  printf "%-38s %8.3f %14.3g\n", "python3 resample_poly 889/6875", sr, n / sr
  printf "rtw-filter:   %.2fx faster than SciPy, %.2fx the time of cat\n", sf / f, f / c
  printf "rtw-resample: %.2fx faster than SciPy, %.2fx the time of cat\n", sr / r, r / c
}'
