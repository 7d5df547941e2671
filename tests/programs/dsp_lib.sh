# Shared by tests/programs/{filter,resample,integrate}.sh: the input stream and a comparison
# with the SciPy outputs of tools/dev/make_golden_dsp.py (tests/data/dsp/prog_*).
source "$RTW_SOURCE/tests/programs/lib.sh"
D="$RTW_TEST_DATA/dsp"
check rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -i "$D/prog_in.csv" -o in.rtw

# close NAME OUT CHANNEL REL RATE [DOMAIN START]: channel CHANNEL of OUT equals the golden
# vector NAME (same length) within REL times its peak.
close() {
  local name=$1 out=$2 ch=$3 rel=$4 rate=$5 domain=${6:-time} start=${7:-0}
  local peak len json err count
  peak=$(awk -v n="$name" '$1 == n { print $2 }' "$D/prog_peaks.txt")
  len=$(awk -v n="$name" '$1 == n { print $3 }' "$D/prog_peaks.txt")
  check rtw-convert --from raw --format f64 --channels 1 --rate "$rate" --domain "$domain" \
    --start "$start" -i "$D/$name.f64" -o want.rtw
  json=$(rtw-compare "$out" want.rtw --channels "$ch" ch0 --json) || die "rtw-compare failed"
  err=$(echo "$json" | sed 's/.*"max_abs_error": \([^,]*\),.*/\1/')
  count=$(echo "$json" | sed 's/.*"count": \([^,]*\),.*/\1/')
  [ "$count" = "$len" ] || die "$name: $count samples compared, expected $len"
  awk -v e="$err" -v p="$peak" -v r="$rel" 'BEGIN { exit !(e <= r * p) }' ||
    die "$name: max abs error $err above $rel * peak $peak"
}

# frames FILE: number of frames of a stream.
frames() { rtw-info "$1" | sed -n 's/.*frames \([0-9]*\),.*/\1/p'; }
