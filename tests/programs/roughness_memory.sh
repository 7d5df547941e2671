# rtw-roughness reads a journey block by block: the peak memory is the same for 1 km and 8 km of
# a time-domain profile (2000 Hz at 10 m/s: 100 s and 800 s), and every 20 m section is there.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the journeys failed"
import numpy as np, rtwstream
rng = np.random.default_rng(5)
lam = 10 ** (-(4 + np.arange(22)) / 10); phase = 2 * np.pi * rng.random(22)
for name, length in (("short", 1000), ("long", 8000)):
    t = np.arange(int(length / 10 * 2000)) / 2000
    x = 10 * t + 3 * np.sin(2 * np.pi * t / 13)
    z = np.zeros_like(x)
    for l, p in zip(lam, phase):
        z += 1e-6 * np.sin(2 * np.pi * x / l + p)
    hdr = rtwstream.make_header(2, "time", 2000, fmt="f32", channel_names=["profile", "position"], units=["m", "m"])
    rtwstream.write(name + ".rtw", hdr, np.column_stack([z, x]))
PY
for n in short long; do
  /usr/bin/time -f %M -o $n.rss rtw-roughness -i $n.rtw -o $n.csv 2> $n.err || die "$n: $(cat $n.err)"
done
head -1 short.csv | awk -F, '{ exit !(NF == 2 + 49 + 2) }' || die "short: $(head -1 short.csv | cut -c1-200)"
head -1 long.csv | awk -F, '{ exit !(NF == 2 + 399 + 2) }' || die "long: sections $(head -1 long.csv | awk -F, '{ print NF }')"
# The same track under both: the first sections agree.
[ "$(cut -d, -f1-30 short.csv)" = "$(cut -d, -f1-30 long.csv)" ] || die "the first sections differ"
short=$(cat short.rss) long=$(cat long.rss)
/usr/bin/python3 -c "import sys; s, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.2 * s else 1)" "$short" "$long" \
  || die "peak memory grows with the journey: $short kB for 1 km, $long kB for 8 km"
echo "peak RSS: $short kB (1 km), $long kB (8 km)"
# --from-aba and --fit-transfer read block by block too: the same journeys with an ABA (the
# profile through a flat transfer) and a speed channel.
/usr/bin/python3 - <<'PY' || die "making the ABA journeys failed"
import numpy as np, rtwstream
for name in ("short", "long"):
    hdr, d = rtwstream.read(name + ".rtw")
    t = np.arange(len(d)) / 2000
    v = 10 + 3 * 2 * np.pi / 13 * np.cos(2 * np.pi * t / 13)
    out = rtwstream.make_header(4, "time", 2000, fmt="f32", channel_names=["aba", "position", "speed", "profile"], units=["m/s^2", "m", "m/s", "m"])
    rtwstream.write(name + "_aba.rtw", out, np.column_stack([1e6 * d[:, 0], d[:, 1], v, d[:, 0]]))
PY
for n in short long; do
  /usr/bin/time -f %M -o $n.fit.rss rtw-roughness --fit-transfer --train ${n}_aba.rtw --channel aba --reference profile \
    --contact-length 0 --despike 0 --shortest-reference 0 --max-speed-change 1 -o $n.transfer 2> $n.err || die "$n fit: $(cat $n.err)"
  /usr/bin/time -f %M -o $n.aba.rss rtw-roughness --from-aba --transfer short.transfer --max-speed-change 1 \
    -i ${n}_aba.rtw -o $n.aba.csv 2> $n.err || die "$n --from-aba: $(cat $n.err)"
done
[ "$(cut -d, -f1-30 short.aba.csv)" = "$(cut -d, -f1-30 long.aba.csv)" ] || die "--from-aba: the first sections differ"
for what in fit aba; do
  short=$(cat short.$what.rss) long=$(cat long.$what.rss)
  /usr/bin/python3 -c "import sys; s, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.2 * s else 1)" "$short" "$long" \
    || die "$what: peak memory grows with the journey: $short kB for 1 km, $long kB for 8 km"
  echo "$what peak RSS: $short kB (1 km), $long kB (8 km)"
done
