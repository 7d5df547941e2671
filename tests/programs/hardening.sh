# Hardening as programs: limits before allocation, memory bounded by channels and block size,
# no non-finite output from finite input, signals leave no temporary file, one-line messages.
source "$(dirname "$0")/lib.sh"

# Peak RSS in KB and CPU seconds (user + system: the machine may be shared, so wall time says
# little) of a command (GNU time), its exit status ignored.
measure() {
  /usr/bin/time -f '%M %U %S' -o "$WORK/time" "$@" >/dev/null 2>&1 || true
  tail -1 "$WORK/time" | awk '{ print $1, $2 + $3 }'
}
# The sanitizers multiply memory and time: the limits are checked on an ordinary build only.
sanitized=0
ldd "$RTW_BIN/rtw-info" 2>/dev/null | grep -q 'lib[at]san' && sanitized=1
within() {  # within KB_LIMIT SECONDS_LIMIT CMD...: peak RSS and time below the limits
  local kb=$1 s=$2; shift 2
  read -r got_kb got_s <<<"$(measure "$@")"
  [ "$sanitized" = 1 ] && return 0
  [ "$got_kb" -lt "$kb" ] || die "'$*' peaked at $got_kb KB (limit $kb)"
  awk -v a="$got_s" -v b="$s" 'BEGIN { exit !(a < b) }' || die "'$*' took $got_s s (limit $s)"
}

/usr/bin/python3 - <<'PY' || die "python3 failed"
import math, struct
def stream(path, names, units, rate, frames, fmt='d', extra=''):
    n = len(names)
    h = 'RTW1\nchannels: %d\nformat: %s\ndomain: time\nrate: %s\nnames: %s\nunits: %s\n%s\n' % (
        n, 'f64' if fmt == 'd' else 'f32', rate, ' '.join(names), ' '.join(units), extra)
    with open(path, 'wb') as f:
        f.write(h.encode())
        for fr in frames: f.write(struct.pack('<%d%s' % (n, fmt), *fr))
stream('sine.rtw', ['a'], ['m/s^2'], 1000, [[math.sin(i * 0.01)] for i in range(2000)])
stream('wide.rtw', ['c%d' % i for i in range(4096)], ['m'] * 4096, 1000,
       [[1e-3 * (i + 1)] * 4096 for i in range(3)])
stream('big.rtw', ['a'], ['m/s^2'], 1000, [[1e308 if i % 2 else -1e308] for i in range(3000)])
stream('bigc.rtw', ['a'], ['m/s^2'], 1000, [[1.75e308]] * 50)  # overshoot of the step: Inf
stream('big32.rtw', ['a'], ['m/s^2'], 1000, [[3.35e38]] * 200, 'f')  # the step overshoots past 3.4e38
stream('prof.rtw', ['profile'], ['m'], 1000, [[1e-3 * math.sin(i * 0.05)] for i in range(500)])
stream('tiny_rate.rtw', ['a'], ['-'], '5e-324', [[1.0]])
stream('esc.rtw', ['a'], ['-'], '1\x1b[31m', [[1.0]])
# A valid header of almost 64 KiB: the output header, with its history line, would be larger.
stream('fat.rtw', ['a'], ['-'], 1000, [[0.0]] * 20, extra='note: ' + 'x' * 65440 + '\n')
# Wide streams for the programs that need named channels: rtw-cnn and rtw-train (4091 channels,
# so that --both's five derived ones make 4096), rtw-align, rtw-defects (a journey with position
# and speed), rtw-roughness (a profile in space).
rest = ['c%d' % i for i in range(3, 4096)]
stream('wide_nn.rtw', ['aba_right', 'profile_right', 'c2'] + rest[:-5], ['m/s^2', 'm', 'm'] + ['m'] * (len(rest) - 5),
       2667, [[1e-3 * (i + 1)] * 4091 for i in range(3)])
stream('wide_j.rtw', ['aba_left', 'position', 'speed'] + rest, ['m/s^2', 'm', 'm/s'] + ['m'] * len(rest), 2667,
       [[0.1 * i, 85 + 0.01 * i, 5] + [0.0] * len(rest) for i in range(3)])
h = 'RTW1\nchannels: 4096\nformat: f64\ndomain: space\nrate: 500\nnames: profile_left %s\nunits: m %s\n\n' % (
    ' '.join(['p%d' % i for i in range(1, 4096)]), ' '.join(['m'] * 4095))
with open('wide_s.rtw', 'wb') as f:
    f.write(h.encode())
    for i in range(3): f.write(struct.pack('<4096d', *([1e-4 * i] * 4096)))
# A model whose header names a huge architecture in a file of a few bytes.
with open('huge.rtwm', 'wb') as f:
    f.write(b'RTWM1\nencoder: 4096:4095:1,4096:4095:1,1:1:1\ndecoder: 1:1:1\nactivation: tanh\n\n')
PY

# 1. Option ranges checked before anything is allocated.
fails 2 'padlen must be 0..16777216, not 1000000000' rtw-filter --lowpass 10 --padlen 1000000000 -i sine.rtw
within 100000 1 rtw-filter --lowpass 10 --padlen 10000000 -i sine.rtw
fails 1 'needs more than the pad length 10000000' rtw-filter --lowpass 10 --padlen 10000000 -i sine.rtw
fails 2 'cut-off is too low for the sample rate' rtw-integrate --method trapezoid --highpass 1e-9 -i sine.rtw
within 100000 1 rtw-integrate --method trapezoid --highpass 1e-9 -i sine.rtw
fails 2 'threads must be 0 \(one per core\) to 256' rtw-filter --lowpass 10 --threads 100000 -i sine.rtw
fails 2 'rate must be a rate from 1e-06 to 1e\+09.*not 0$|not 0 ' rtw-resample --rate 0 -i sine.rtw
fails 2 '\-\-rate must be a rate' rtw-convert --from raw --format f64 --channels 1 --rate 0 -i sine.rtw
fails 1 "'rate' must be a number from 1e-06 to 1e\+09" rtw-info tiny_rate.rtw
fails 2 'max-shift must lie in \(0, 1e4\] m' rtw-align --max-shift 1e9 --reference wide_s.rtw -i wide_j.rtw
fails 2 'drift-hop must lie in \[0.01, window\] m' rtw-align --drift-hop 1e-300 --reference wide_s.rtw -i wide_j.rtw
fails 2 'trust-window must lie in \(0, 86400\] s, not 1e\+12' rtw-cnn --model "$RTW_SOURCE/data/models/default.rtwm" \
  --both --channel aba_right --trust-window 1e12 -i wide_nn.rtw
fails 2 'batch must be 1 to 1024' rtw-train --batch 2000000000 --train wide_nn.rtw --val wide_nn.rtw -o m.rtwm
fails 2 'section 1e-300 m is shorter than 8 samples' rtw-roughness --section 1e-300 -i wide_s.rtw
fails 2 'journeys must be at most 999' rtw-synth --out syn --journeys 2000000000
no_file syn
# A model header is checked against the file's size before any layer is allocated.
within 100000 1 rtw-cnn --model huge.rtwm --encode --channel aba_right -i wide_nn.rtw
fails 1 'huge.rtwm: .*' rtw-cnn --model huge.rtwm --encode --channel aba_right -i wide_nn.rtw

# 2. A 4096-channel stream of 3 frames through every program: well under a second and 100 MB.
within 100000 1 rtw-info wide.rtw
within 100000 1 rtw-convert --to csv -i wide.rtw
within 100000 1 rtw-convert --to raw --format f32 -i wide.rtw
within 100000 1 rtw-compare wide.rtw wide.rtw
within 100000 1 rtw-resample --rate 500 -i wide.rtw
within 100000 1 rtw-integrate --method trapezoid --highpass 0 --replace -i wide.rtw
within 100000 1 rtw-filter --lowpass 10 --causal -i wide.rtw
within 100000 1 rtw-filter --lowpass 10 --padlen 0 -i wide.rtw
within 100000 1 rtw-plot -o wide.png wide.rtw:c7
rtw-qcar params --example > car.params || die "params"
within 100000 1 rtw-qcar simulate --params car.params --channel c0 --method exact --replace -i wide.rtw
within 100000 1 rtw-qcar invert --params car.params --channel c0 --replace -i wide.rtw
M="$RTW_SOURCE/data/models/default.rtwm"
within 100000 1 rtw-cnn --model "$M" --both --channel aba_right -i wide_nn.rtw
within 100000 1 rtw-cnn --model "$M" --encode --replace --channel aba_right -i wide_nn.rtw
within 100000 1 rtw-train --epochs 1 --window 16 --batch 1 --train wide_nn.rtw --val wide_nn.rtw -o wide.rtwm
within 100000 1 rtw-align --reference wide_s.rtw -i wide_j.rtw
within 100000 1 rtw-align --rigid --reference wide_s.rtw -i wide_j.rtw
within 100000 1 rtw-resample --to-space --position position -i wide_j.rtw
within 100000 1 rtw-defects wide_j.rtw
within 100000 1 rtw-roughness --section 0.004 -i wide_s.rtw
within 100000 1 rtw-qcar fit --params car.params --u c0 --a c1 -i wide.rtw
check rtw-filter --lowpass 10 --padlen 0 -i wide.rtw -o wide_f.rtw
[ "$(head -c 100000 wide_f.rtw | grep -a -c '^channels: 4096$')" = 1 ] || die "wide filter output"
# A derived channel past 4096 is refused as such.
fails 1 'stream would have 8192 channels, more than 4096' rtw-integrate --method trapezoid --highpass 0 -i wide.rtw

# 3. No non-finite sample from finite input.
fails 1 'stdin: output channel a sample [0-9]+ would be (NaN|infinite)' sh -c 'rtw-filter --lowpass 10 < big.rtw'
fails 1 'output channel a sample [0-9]+ would be (NaN|infinite)' rtw-filter --lowpass 10 --causal -i bigc.rtw -o out.rtw
no_file out.rtw
fails 1 'output channel a sample [0-9]+ is .*beyond the f32 range' rtw-filter --lowpass 10 --causal -i big32.rtw
printf 'a\n1\n1e400\n' > huge.csv
fails 1 "huge.csv: line 3, column a: '1e400' is beyond the range of a double" rtw-convert --from csv --rate 1 -i huge.csv
printf 'a\n1e300\n' | rtw-convert --from csv --rate 1 > e300.rtw || die "e300"
fails 1 'sample 0 is 1e\+300, beyond the f32 range' rtw-convert --to raw --format f32 -i e300.rtw
fails 1 'output channel a_velocity sample [0-9]+ would be infinite' rtw-integrate --no-trust --method trapezoid --highpass 0 -i bigc.rtw
fails 1 'bigc.rtw: output channel a sample [0-9]+ would be infinite' rtw-resample --rate 500 -i bigc.rtw
# Statistics of finite data are finite; plots of them draw.
rtw-info big.rtw > info.txt || die "info big"
! grep -qiE 'nan|inf' info.txt || die "rtw-info: non-finite statistics of finite data: $(cat info.txt)"
rtw-compare --json big.rtw big.rtw > cmp.json || die "compare big"
! grep -qE 'null|nan|inf' cmp.json || die "rtw-compare: $(cat cmp.json)"
# (Render.FiniteDataNearTheDoubleRangeIsDrawnToTheEdges checks the pixels; here the program.)
check rtw-plot -o big.png big.rtw:a

# One position sample 1e6 m off in a 2000-frame journey at 1 m/s: counted and named (exit 1), or
# bridged with --bridge, never a grid of 5e8 points; a real grid over 2^25 values is refused.
/usr/bin/python3 - <<'PY' || die "python3 failed"
import struct
h = 'RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 1000\nnames: aba position\nunits: m/s^2 m\n\n'
with open('jump.rtw', 'wb') as f:
    f.write(h.encode())
    for i in range(2000): f.write(struct.pack('<2d', 0.0, 1e-3 * i + (1e6 if i == 700 else 0)))
with open('far.rtw', 'wb') as f:
    f.write(h.encode())
    for i in range(3): f.write(struct.pack('<2d', 0.0, 1e5 * i))
PY
fails 1 'jump.rtw: 1 position sample jump faster than 100 m/s \(--max-speed\): sample 700 at 1000000.7 m; --bridge' rtw-resample --to-space --position position -i jump.rtw
within 100000 1 rtw-resample --to-space --position position -i jump.rtw
rtw-resample --to-space --position position --bridge -i jump.rtw -o bridged.rtw 2>bridge.err || die "bridge: $(cat bridge.err)"
grep -q 'warning: bridged 1 position sample jump faster than 100 m/s (--max-speed): sample 700 at 1000000.7 m' bridge.err ||
  die "no warning for the bridged glitch: $(cat bridge.err)"
[ "$(rtw-info bridged.rtw | sed -n 's/.*frames \([0-9]*\),.*/\1/p')" = 1000 ] || die "bridged grid: $(rtw-info bridged.rtw)"
fails 1 'far.rtw: .*2\^25' rtw-resample --to-space --position position --max-speed 1e9 -i far.rtw
within 100000 1 rtw-resample --to-space --position position --max-speed 1e9 -i far.rtw

# 4. Signals remove the temporary output and end the program by the signal (128 + signal).
set -m  # background jobs get SIGINT like foreground ones
mkfifo feed
for sig in INT TERM HUP; do
  rtw-filter --lowpass 10 --causal -i feed -o sig.rtw &
  pid=$!
  exec 3>feed  # held open: the filter waits for more input with its temporary file open
  cat sine.rtw >&3
  for _ in $(seq 100); do ls sig.rtw.tmp.* >/dev/null 2>&1 && break; sleep 0.02; done
  ls sig.rtw.tmp.* >/dev/null 2>&1 || die "no temporary file to interrupt"
  kill -"$sig" "$pid"
  status=0; wait "$pid" || status=$?
  exec 3>&-
  [ "$status" = $((128 + $(kill -l "$sig"))) ] || die "SIG$sig: exit $status"
  no_file sig.rtw
done
set +m

# 5. One line, the exact cause, control characters escaped.
fails 1 "'rate' must be .*not '1\\\\x1b\[31m'" rtw-info esc.rtw
fails 1 'rtw-info: error: a\\nb\\x1b: cannot open: No such file or directory' rtw-info "$(printf 'a\nb\033')"
! grep -q $'\033' "$WORK/stderr" || die "raw ESC on stderr"
printf 'a\n1\n2\0003\n' > nul.csv
fails 1 "line 3, column a: '2\\\\x003' is not a number" rtw-convert --from csv --rate 1 -i nul.csv
fails 1 '^rtw-info: error: stdin: is a directory$' sh -c 'rtw-info < /'
fails 1 'error: /: is a directory$' rtw-qcar simulate --params / -i sine.rtw
fails 1 'stdout: the output header would be [0-9]+ bytes, more than the 64 KiB' rtw-filter --lowpass 10 --padlen 0 -i fat.rtw
check rtw-info fat.rtw  # the input header itself is within the limit
# SUNDIALS' own error text is off: one rtw line (k_us 1e300 makes CVODE fail).
sed 's/^k_us: .*/k_us: 1e300/' car.params > stiff.params
grep -q '^k_us: 1e300' stiff.params || die "no k_us in car.params"
fails 1 'prof.rtw: .*CVODE' rtw-qcar simulate --params stiff.params -i prof.rtw
# No message or help names a program that does not exist.
for name in $(grep -rhoE '\brtw-[a-z]+' "$RTW_SOURCE/src" "$RTW_SOURCE/tools"/*.cpp | sort -u); do
  [ -x "$RTW_BIN/$name" ] || [ -f "$RTW_SOURCE/man/$name.5" ] ||
    die "the sources name '$name', which is neither a program nor a file format"
done

# 6. CSV: RFC 4180 quoting in and out; --axis refuses a name a channel has.
printf '"a","b"\n"1.5","-2"\n3,"4"\n' > q.csv
check rtw-convert --from csv --rate 1 -i q.csv -o q.rtw
[ "$(rtw-convert --to csv -i q.rtw | tr '\n' ' ')" = "a,b 1.5,-2 3,4 " ] || die "quoted fields"
fails 1 "line 2, column a: '1,5' is not a number" sh -c "printf 'a,b\n\"1,5\",2\n' | rtw-convert --from csv --rate 1"
[ "$(rtw-convert --to csv --axis 'x,y' -i q.rtw | head -1)" = '"x,y",a,b' ] || die "axis name not quoted"
# A quoted header field with a comma is one field (then refused as a channel name, not split).
fails 1 "bad channel name 'a,x'" sh -c "printf '\"a,x\",b\n1,2\n' | rtw-convert --from csv --rate 1"
fails 1 "--axis a: the stream has a channel 'a' already" rtw-convert --to csv --axis a -i q.rtw

# 7. rtw-qcar fit on pure noise: warnings on stderr and in the report; --strict exits 1.
/usr/bin/python3 - <<'PY' || die "python3 failed"
import random, struct
random.seed(2)
h = 'RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 1000\nnames: profile aba\nunits: m m/s^2\n\n'
with open('noise.rtw', 'wb') as f:
    f.write(h.encode())
    for i in range(3000): f.write(struct.pack('<2d', 1e-3 * random.gauss(0, 1), random.gauss(0, 1)))
PY
rtw-qcar fit --params car.params --global-evals 150 --max-iterations 30 -i noise.rtw -o fit.params \
  2>fit.err || die "fit: $(cat fit.err)"
grep -q 'rtw-qcar: warning: \|^warning: ' fit.err || die "fit: no warning on stderr: $(cat fit.err)"
grep -q '^# warning: ' fit.params || die "fit: no warning in the report"
grep -q 'predicting zero: RMSE' fit.params || die "fit: no zero baseline in the report"
fails 1 'noise.rtw: fit: .*\(--strict' rtw-qcar fit --strict --quiet --params car.params \
  --global-evals 150 --max-iterations 30 -i noise.rtw -o strict.params
no_file strict.params

# 8. rtw-integrate's memory is bounded as rtw-filter's: the same at two input lengths (1 and 4
# million samples), and about twice the filter's on the same input (two drift high-passes in a
# row plus the input channel held back for their latency). An 8 Hz cut-off keeps the filters'
# blocks (and the test) small; bench/memory.sh measures the defaults on long inputs.
if [ "$sanitized" = 0 ]; then
  /usr/bin/python3 - <<'PY' || die "python3 failed"
import array, math
base = array.array('d', (math.sin(0.001 * i) for i in range(1 << 18))).tobytes()
for reps, path in ((4, 'n1.rtw'), (16, 'n4.rtw')):
    with open(path, 'wb') as f:
        f.write(b'RTW1\nchannels: 1\nformat: f64\ndomain: time\nrate: 20625\nnames: aba\nunits: m/s^2\n\n')
        for _ in range(reps): f.write(base)
PY
  read -r i1 _ <<<"$(measure rtw-integrate --method trapezoid --times 2 --highpass 8 --threads 1 -i n1.rtw)"
  read -r i4 _ <<<"$(measure rtw-integrate --method trapezoid --times 2 --highpass 8 --threads 1 -i n4.rtw)"
  read -r f4 _ <<<"$(measure rtw-filter --highpass 8 --order 2 --threads 1 -i n4.rtw)"
  echo "peak RSS: rtw-integrate $i1 KB (2^20 samples), $i4 KB (2^22); rtw-filter $f4 KB (2^22)" >&2
  [ "$i4" -lt $((i1 * 115 / 100 + 5000)) ] || die "rtw-integrate grows with the input: $i1 KB -> $i4 KB"
  [ "$((i4 * 100 / f4))" -le 250 ] || die "rtw-integrate $i4 KB is more than 2.5 x rtw-filter's $f4 KB"
fi

# --- lead ---
# CVODE in bounded work: k_us 1e300 (the wheel at 6e147 Hz) is refused before integration with
# every solver; adams with a dense or band solver used to loop without end.
for solver in "" "--multistep adams --linear-solver dense" "--linear-solver band" \
  "--multistep bdf --linear-solver dense"; do
  # shellcheck disable=SC2086
  fails 1 "prof.rtw: the model's fastest mode \(.* Hz\) is more than 10000 times the sample rate" \
    timeout 60 rtw-qcar simulate --params stiff.params $solver -i prof.rtw
done

# --- align ---
# A 2 kHz journey (rtw-synth makes 1 kHz and up) aligns without --bandpass: the default band-pass
# ends at 3/4 of the Nyquist frequency where 1000 Hz does not fit, and a given HI above the
# Nyquist frequency is refused naming the option. A survey stored back to front, or of another
# track, is aligned but flagged: low_confidence, a warning on stderr and in the report
# (reference_match), and the header key align_reference_match; the right survey is not.
export PYTHONPATH="$RTW_SOURCE/python"
/usr/bin/python3 - <<'PY' || die "making the align journeys failed"
import numpy as np, rtwstream
def rail(seed):
    rng = np.random.default_rng(seed)
    lam = 0.1 * 30 ** rng.random(25); k = 2 * np.pi / lam; a = 2e-4 * lam; phi = 2 * np.pi * rng.random(25)
    def h(x, d=0):
        arg = np.outer(x, k) + phi
        return (a * (np.sin(arg) if d == 0 else -k * k * np.sin(arg))).sum(1)
    return h
h, other = rail(4), rail(5)
v = 4.0
for rate in (2000, 1000):
    t = np.arange(int(40 / v * rate)) / rate
    x = 30 + v * t
    hdr = rtwstream.make_header(2, "time", float(rate), channel_names=["aba_left", "position"], units=["m/s^2", "m"])
    rtwstream.write("aj%d.rtw" % rate, hdr, np.column_stack([h(x, 2) * v * v, x + 0.8]))
xr = 20 + np.arange(int(60 / 0.002)) * 0.002
def ref(name, values):
    rtwstream.write(name, rtwstream.make_header(1, "space", 500, start=20, channel_names=["profile_left"], units=["m"]), values[:, None])
ref("aref.rtw", h(xr)); ref("arev.rtw", h(xr)[::-1].copy()); ref("aother.rtw", other(xr))
PY
for rate in 2000 1000; do
  rtw-align --reference aref.rtw --report a$rate.json < aj$rate.rtw > a$rate.out 2> a$rate.err \
    || die "$rate Hz journey without --bandpass: $(cat a$rate.err)"
  /usr/bin/python3 -c '
import json, sys; r = json.load(open(sys.argv[1]))
assert abs(r["shift_m"] - 0.8) < 3e-3 and r["low_confidence"] is False and "reference_match" not in r, r
' a$rate.json || die "$rate Hz report: $(head -c 400 a$rate.json)"
done
fails 2 'bandpass HI 1000 must lie below the Nyquist frequency 1000 \(rate 2000\)' \
  rtw-align --reference aref.rtw --bandpass 1 1000 -i aj2000.rtw -o anyq.rtw
no_file anyq.rtw
for case in rev:reversed other:unrelated; do
  f=${case%%:*} want=${case#*:}
  rtw-align --reference a$f.rtw --report a$f.json -i aj2000.rtw -o a$f.out 2> a$f.err \
    || die "$want reference: not a flagged result: $(cat a$f.err)"
  grep -q "^rtw-align: warning: aj2000.rtw: the reference correlates" a$f.err \
    || die "$want reference: no warning: $(cat a$f.err)"
  /usr/bin/python3 -c '
import json, sys; r = json.load(open(sys.argv[1]))
assert r["reference_match"] == sys.argv[2] and r["low_confidence"] is True, r
assert any("reversed in position" in w for w in r["warnings"]), r["warnings"]
' a$f.json $want || die "$want reference report: $(head -c 600 a$f.json)"
  rtw-info a$f.out | grep -qx "  align_reference_match: $want" || die "$want reference: header key"
done

# --- formats ---
# The response (rtw-wiener(5)) and model (rtwm(5)) readers refuse what their pages exclude,
# naming the file and the line, and a filter that would overflow is blamed on its file, not on
# the input stream.
PYTHONPATH="$RTW_SOURCE/python" /usr/bin/python3 - <<'PY' || die "python3 failed"
import math, struct
import numpy as np
import rtwm_torch
with open('wx.rtw', 'wb') as f:
    f.write(b'RTW1\nchannels: 1\nformat: f64\ndomain: time\nrate: 100\nnames: x\nunits: m/s^2\n\n')
    f.write(struct.pack('<400d', *(math.sin(0.3 * i) for i in range(400))))
def response(path, segment='8', bin1='12.5 0.5 0.25 0.5 1'):
    head = ['kind: wiener', 'domain: time', 'rate: 100', 'input: x', 'input_unit: m/s^2',
            'target: y', 'target_unit: m', 'window: hann', 'detrend: constant',
            'segment: ' + segment, 'overlap: 4', 'segments: 3', 'shrink: none',
            'min_coherence: 0', 'coherence_bound: 0', 'target_rms: 1', 'bins: 5',
            'columns: frequency re im coherence syy']
    bins = ['0 0 0 0 1', bin1, '25 0.5 0 0.5 1', '37.5 0.5 0 0.5 1', '50 0.5 0 0.5 1']
    with open(path, 'w') as f:  # magic, 18 header lines, the empty line: bin 1 on line 22
        f.write('RTWH1\n' + ''.join(l + '\n' for l in head) + '\n' + ''.join(b + '\n' for b in bins))
response('w_good.txt')
response('w_coherence.txt', bin1='12.5 0.5 0.25 -0.5 1')
response('w_segment.txt', segment='2e9')
response('w_huge.txt', bin1='12.5 1e308 0 0.5 1')
# A version-2 model whose encoder's linear path has taps near FLT_MAX (finite, each one).
layers = [(np.full((1, 1, 1), 0.5, np.float32), np.zeros(1, np.float32), 1)]
header = dict(rtwm_torch.default_header(100), input='x', input_unit='m/s^2', input_std='1')
enc = rtwm_torch.Net(layers, (np.full(4, 3e38, np.float32), 0.0, 2))
rtwm_torch.write_rtwm('w_taps.rtwm', header, enc, rtwm_torch.Net(layers), 'tanh')
enc = rtwm_torch.Net(layers, (np.full(4, 0.25, np.float32), 0.0, 2))
rtwm_torch.write_rtwm('w_model.rtwm', header, enc, rtwm_torch.Net(layers), 'tanh')
PY
check rtw-wiener apply --response w_good.txt -i wx.rtw -o w_out.rtw
fails 1 'w_coherence.txt: line 22: bin 1: coherence -0.5 is outside \[0, 1\]' \
  rtw-wiener apply --response w_coherence.txt -i wx.rtw -o w_out.rtw
# A segment past the cap: the message names the cap (the other conditions all hold).
fails 1 "w_segment.txt: line 11: 'segment' must be even, from 8 to 67108864" \
  rtw-wiener apply --response w_segment.txt -i wx.rtw -o w_out.rtw
fails 1 'w_huge.txt: line 22: bin 1: the filter.s gain' \
  rtw-wiener apply --response w_huge.txt -i wx.rtw -o w_out.rtw
check rtw-cnn --model w_model.rtwm --encode --channel x -i wx.rtw -o w_out.rtw
fails 1 "w_taps.rtwm: the encoder's linear path has a gain" \
  rtw-cnn --model w_taps.rtwm --encode --channel x -i wx.rtw -o w_out.rtw

# --- cond ---
# rtw-roughness names a section by the start meant, not k x section's rounding (9 x 0.016 m is
# 0.14400000000000002 in binary).
/usr/bin/python3 -c '
import math
print("profile")
for i in range(400):
    print(repr(1e-6 * math.sin(0.3 * i)))
' | rtw-convert --from csv --rate 2000 --domain space --units m > fine_s.rtw || die "rtw-convert"
check rtw-roughness --section 0.016 -i fine_s.rtw -o fine.csv
head -1 fine.csv | grep -q ',s0.128,s0.144,s0.16,' || die "section names: $(head -1 fine.csv)"
head -1 fine.csv | grep -q '000000' && die "unrounded section names: $(head -1 fine.csv)"
# rtw-defects with a grid finer than its high-passes allow names --spacing and the finest grid
# allowed (3.8e-06 m for the 5 m high-passes), not a cut-off the user never gave.
printf 'aba_left,position,speed\n0,0,5\n0,0.0005,5\n0,0.001,5\n' |
  rtw-convert --from csv --rate 10000 --units 'm/s^2 m m/s' > fine_j.rtw || die "rtw-convert"
fails 2 '^rtw-defects: error: --spacing 1e-09 m is too fine .*: at least 3.8e-06 m' \
  rtw-defects --spacing 1e-9 fine_j.rtw -o fine.csv
grep -q 'cut-off' "$WORK/stderr" && die "names a cut-off: $(cat "$WORK/stderr")"
fails 2 'drift-wavelength.*at least' rtw-defects --drift-wavelength 1e9 fine_j.rtw -o fine2.csv
no_file fine2.csv

# --- pos ---
# rtw-resample --to-space streams its grid: a 16 KB, 10 m journey mapped at 1e-5 and at 1e-6 m
# (1e6 and 1e7 grid points, 8 and 80 MB of output) peaks at the same RSS, in both directions
# (a decreasing journey's grid waits in a temporary file, not in memory), and every point is
# written.
/usr/bin/python3 - <<'PY' || die "python3 failed"
import struct
h = 'RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 1000\nnames: aba position\nunits: m/s^2 m\n\n'
for path, sign in (('ten_up.rtw', 1), ('ten_down.rtw', -1)):
    with open(path, 'wb') as f:
        f.write(h.encode())
        for i in range(1000): f.write(struct.pack('<2d', (i % 7) * 0.1, 50 + sign * 0.01 * i))
PY
for dir in up down; do
  read -r coarse _ <<<"$(measure rtw-resample --to-space --position position --spacing 1e-5 -i ten_$dir.rtw)"
  read -r fine _ <<<"$(measure rtw-resample --to-space --position position --spacing 1e-6 -i ten_$dir.rtw)"
  echo "peak RSS of rtw-resample --to-space ($dir): $coarse KB at 1e-5 m, $fine KB at 1e-6 m" >&2
  if [ "$sanitized" = 0 ]; then
    [ "$fine" -lt $((coarse * 115 / 100 + 5000)) ] ||
      die "rtw-resample --to-space ($dir) grows with the grid: $coarse KB -> $fine KB"
    [ "$fine" -lt 60000 ] || die "rtw-resample --to-space ($dir) peaked at $fine KB at 1e-6 m"
  fi
  rtw-resample --to-space --position position --spacing 1e-6 -i ten_$dir.rtw -o fine_$dir.rtw ||
    die "to-space $dir at 1e-6 m"
  [ "$(rtw-info fine_$dir.rtw | sed -n 's/.*frames \([0-9]*\),.*/\1/p')" = 9990001 ] ||
    die "fine grid ($dir): $(rtw-info fine_$dir.rtw)"
  rm fine_$dir.rtw
done

# --- synth ---
# rtw-synth builds its data set in DIR.tmp.XXXXXX: SIGINT and SIGTERM remove that folder with
# everything already in it (tens of MB after two seconds of --line 1000), and the program ends
# by the signal.
set -m  # background jobs get SIGINT like foreground ones
for sig in INT TERM; do
  rtw-synth --out long --line 1000 --threads 2 2>/dev/null &
  pid=$!
  for _ in $(seq 200); do [ -n "$(find long.tmp.* -name '*.rtw' 2>/dev/null)" ] && break; sleep 0.02; done
  sleep 2
  [ -n "$(ls -d long.tmp.* 2>/dev/null)" ] || die "SIG$sig: no temporary folder to interrupt"
  kill -"$sig" "$pid"
  status=0; wait "$pid" || status=$?
  [ "$status" = $((128 + $(kill -l "$sig"))) ] || die "rtw-synth SIG$sig: exit $status"
  [ -z "$(ls -d long.tmp.* 2>/dev/null)" ] || die "SIG$sig left $(du -sh long.tmp.*)"
  no_file long
done
set +m
# An explicit --line 0 is outside 0.2..1000 km like 0.1 and 1e6: refused, not taken for "no
# --line" (the default data set).
fails 2 "--line must be between 0.2 and 1000 km, not 0 \(" rtw-synth --out zero --line 0
fails 2 "--line must be between 0.2 and 1000 km, not 0.1 \(" rtw-synth --out zero --line 0.1
fails 2 "--line must be between 0.2 and 1000 km, not 1e\+06 \(" rtw-synth --out zero --line 1e6
no_file zero

# --- opts ---
# rtw-train: an architecture no model file can hold is refused before anything is allocated,
# naming the limit (it was "out of memory").
fails 2 '--encoder and --decoder: [0-9]+ parameters, more than the 536870912 a model file holds' \
  rtw-train --train wide_nn.rtw --val wide_nn.rtw --encoder 4096:4095:1,4096:4095:1,1:9:1 -o m.rtwm
no_file m.rtwm
# rtw-compare without a common channel and rtw-plot on mixed domains name the files.
printf 'a,b\n1,2\n3,4\n' > ab.csv
printf 'c,d\n1,2\n3,4\n' > cd.csv
check rtw-convert --from csv --rate 1 -i ab.csv -o ab.rtw
check rtw-convert --from csv --rate 1 -i cd.csv -o cd.rtw
check rtw-convert --from csv --rate 1 --domain space -i cd.csv -o cd_space.rtw
fails 1 'rtw-compare: error: ab.rtw and cd.rtw: the streams have no channel name in common' \
  rtw-compare ab.rtw cd.rtw
fails 1 "rtw-plot: error: cd_space.rtw: series 'c' is in another domain .*from ab.rtw" \
  rtw-plot -o mixed.png ab.rtw:a cd_space.rtw:c
no_file mixed.png
# rtw-info escapes the control bytes of a header value in its text; JSON has them as \u001b.
printf 'RTW1\nchannels: 1\nformat: f64\ndomain: time\nrate: 1\nnote: \033[31mred\n\n' > esc_value.rtw
rtw-info esc_value.rtw > esc_value.txt || die "rtw-info esc_value.rtw failed"
! grep -q "$(printf '\033')" esc_value.txt || die "rtw-info printed a raw ESC: $(cat -v esc_value.txt)"
grep -qF 'note: \x1b[31mred' esc_value.txt || die "rtw-info: $(cat -v esc_value.txt)"
rtw-info --json esc_value.rtw | grep -qF '"note", "\u001b[31mred"' || die "rtw-info --json"
# rtw-qcar fit -i/--input FILE reads FILE (its CVODE --input, now --interpolant, once took the
# name and fit read standard input); an option of another command is a usage error.
awk 'BEGIN { print "profile"; for (i = 0; i < 2000; i++) printf "%.17g\n", 1e-4 * sin(i / 7) }' \
  > fit_u.csv
check rtw-convert --from csv --rate 1000 --units m -i fit_u.csv -o fit_u.rtw
check rtw-qcar simulate --params car.params --method exact -i fit_u.rtw -o fit_both.rtw
check rtw-qcar fit --input fit_both.rtw --quiet --global-evals 100 --max-iterations 10 \
  -o fit_input.params < /dev/null
grep -q '^m_s: ' fit_input.params || die "fit --input: $(cat fit_input.params)"
fails 2 'fit: --interpolant is for simulate, invert' rtw-qcar fit --interpolant cubic -i fit_both.rtw
fails 2 'simulate: --u is for fit' rtw-qcar simulate --params car.params --u x -i fit_u.rtw
