# python/rtwstream.py reads what the C++ writer writes and writes what the C++ reader reads,
# byte for byte the same as the C++ writer for the same header and samples.
source "$(dirname "$0")/lib.sh"
/usr/bin/python3 -c 'import numpy' || die "NumPy missing (scripts/install-deps --test)"
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 -c '
import random
random.seed(2)
print("aba,position")
for i in range(3000):
    print(f"{random.gauss(0, 3)!r},{100 + i / 2667!r}")
' > in.csv
rtw-convert --from csv --rate 2667 --start 1.5 --units 'm/s^2 m' -i in.csv -o cpp.rtw
/usr/bin/python3 - <<'PY' || die "python side failed"
import numpy as np, rtwstream
h, d = rtwstream.read("cpp.rtw")
rows = [l.split(",") for l in open("in.csv").read().split("\n")[1:] if l]
expected = np.array([[float(a), float(b)] for a, b in rows])
assert d.shape == (3000, 2), d.shape
assert np.array_equal(d, expected), "values differ"
assert rtwstream.names(h) == ["aba", "position"]
assert rtwstream.get(h, "rate") == "2667" and rtwstream.get(h, "start") == "1.5"
# Same header and samples through the Python writer: the same bytes as the C++ writer.
rtwstream.write("py.rtw", h, d)
# A new stream from Python, f32, for the C++ reader.
h2 = rtwstream.make_header(1, "space", 500, "f32", start=-2.5, channel_names=["profile"], units=["m"])
rtwstream.write("py32.rtw", h2, np.array([0.5, -0.25, 1e-3]), history="python test")
PY
same cpp.rtw py.rtw
rtw-info py32.rtw | grep -q '^  profile m 3 -0.25 0.5 ' \
  || die "rtw-info of the Python f32 stream: $(rtw-info py32.rtw)"
rtw-info py32.rtw | grep -qx '  history: python test' || die "history"
[ "$(rtw-convert --to csv -i py32.rtw | tail -1)" = "0.0010000000474974513" ] || die "f32 value"
echo "python stream: ok"
