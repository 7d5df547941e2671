# rtw-defects reads a journey block by block: the peak memory is the same for 1 km and 8 km of
# track (an ABA journey at 4000 Hz and 10 m/s: 100 s and 800 s) within 1.2x, and flat (within
# 5 %) from 4 km to 8 km, once the cascaded zero-phase block filters hold their batches; every
# weld is found.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the journeys failed"
import numpy as np, rtwstream
# A weld dip (0.4 m, 0.3 mm) every 100 m from 30 m and a weld bump (0.6 m, 0.2 mm) 40 m after
# each: a = v^2 z''(x), with 0.05 m/s^2 of noise.
rng = np.random.default_rng(5)
v, rate = 10.0, 4000
for name, length in (("short", 1000), ("mid", 4000), ("long", 8000)):
    x = np.arange(int(length / v * rate)) / rate * v
    a = 0.05 * rng.standard_normal(x.size)
    for c0, l, depth in ((30.0, 0.4, 0.3e-3), (70.0, 0.6, -0.2e-3)):
        xi = (np.mod(x - c0 + 50, 100) - 50) / l
        inside = np.abs(xi) < 0.5
        a[inside] += v * v * depth / 2 * (2 * np.pi / l) ** 2 * np.cos(2 * np.pi * xi[inside])
    hdr = rtwstream.make_header(3, "time", rate, fmt="f32", channel_names=["aba_left", "position", "speed"], units=["m/s^2", "m", "m/s"])
    rtwstream.write(name + ".rtw", hdr, np.column_stack([a, x, np.full(x.size, v)]))
PY
for n in short mid long; do
  /usr/bin/time -f "%M %e %U %S" -o $n.rss rtw-defects $n.rtw -o $n.csv 2> $n.err || die "$n: $(cat $n.err)"
done
# Every weld where it is (within 2 cm), with its sign: 10 + 10, 40 + 40 and 80 + 80 (the noise may add a
# few detections at the threshold, not near a weld).
for n in short mid long; do
  awk -F, 'NR > 1 { r = $3 % 100 } NR > 1 && $2 == "weld" && r > 29.98 && r < 30.02 && $5 > 0 { dips++ }
           NR > 1 && $2 == "weld" && r > 69.98 && r < 70.02 && $5 < 0 { bumps++ }
           END { print dips + 0, bumps + 0 }' $n.csv > $n.found
done
[ "$(cat short.found)" = "10 10" ] || die "short: welds found $(cat short.found): $(cat short.csv)"
[ "$(cat mid.found)" = "40 40" ] || die "mid: welds found $(cat mid.found)"
[ "$(cat long.found)" = "80 80" ] || die "long: welds found $(cat long.found)"
short=$(cut -d' ' -f1 short.rss) mid=$(cut -d' ' -f1 mid.rss) long=$(cut -d' ' -f1 long.rss)
/usr/bin/python3 -c "import sys; s, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.2 * s else 1)" "$short" "$long" \
  || die "peak memory grows with the journey: $short kB for 1 km, $long kB for 8 km"
/usr/bin/python3 -c "import sys; m, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.05 * m else 1)" "$mid" "$long" \
  || die "peak memory grows beyond 4 km: $mid kB for 4 km, $long kB for 8 km"
echo "peak RSS: $short kB (1 km), $mid kB (4 km), $long kB (8 km); wall, user, system s:" \
  "$(cut -d' ' -f2- short.rss) (1 km), $(cut -d' ' -f2- mid.rss) (4 km), $(cut -d' ' -f2- long.rss) (8 km)"
