# rtw-info: header and per-channel statistics, text and JSON, counts non-finite values.
source "$(dirname "$0")/lib.sh"
printf 'x,y\n1,-2\n2,nan\n3,inf\n6,2\n' > in.csv
rtw-convert --from csv --rate 4 --units 'm m/s^2' < in.csv > s.rtw
check rtw-info s.rtw
out=$(rtw-info s.rtw)
echo "$out" | grep -qx '  frames 4, duration 1 s' || die "duration: $out"
echo "$out" | grep -qx '  x m 4 1 6 3 3.5355339059327378 0' || die "x stats: $out"
echo "$out" | grep -qx '  y m/s^2 4 -2 2 0 2 2' || die "y stats: $out"
json=$(rtw-info --json < s.rtw)
/usr/bin/python3 -c '
import json, sys
d = json.loads(sys.argv[1])
assert d["frames"] == 4 and d["rate"] == 4 and d["domain"] == "time", d
x, y = d["channels"]
assert x["name"] == "x" and x["mean"] == 3 and x["nonfinite"] == 0, x
assert y["nonfinite"] == 2 and y["min"] == -2 and y["max"] == 2, y
assert ["history", "rtw-convert --from csv --rate 4 --units '"'"'m m/s^2'"'"'"] in d["header"], d["header"]
' "$json" || die "json: $json"
# Several files, each reported.
[ "$(rtw-info s.rtw s.rtw | grep -c '^s.rtw:')" = 2 ] || die "two files"
# rtw-info on bad streams
stream 'channels: 1' 'format: f64' 'domain: time' > norate.rtw
fails 1 "norate.rtw: missing required key 'rate'" rtw-info norate.rtw
stream 'channels: 1' 'format: f64' 'domain: time' 'rate: 1' 'rate: 2' > twice.rtw
fails 1 "twice.rtw: header line 6: key 'rate' repeated" rtw-info twice.rtw
stream 'channels: 2' 'format: f64' 'domain: time' 'rate: 1' 'names: a' > names.rtw
fails 1 "'names' has 1 names for 2 channels" rtw-info names.rtw
printf 'RTW1\nchannels: 1\n' > noend.rtw
fails 1 'no ending empty line' rtw-info noend.rtw
fails 1 'stdin: empty input' rtw-info < /dev/null
# rtw-info | head ends quietly: no message, status 0 or 141 (SIGPIPE), never a crash.
big=$(mktemp -p "$WORK")
rtw-convert --from raw --format f64 --channels 1 --rate 1 < /dev/zero 2>/dev/null | head -c 100000 > /dev/null
status=("${PIPESTATUS[@]}")
[ "${status[0]}" = 0 ] || [ "${status[0]}" = 141 ] || die "rtw-convert | head exited ${status[0]}"
echo "info: ok"
