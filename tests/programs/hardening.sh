# Issue 12 as programs: limits before allocation, memory bounded by channels and block size,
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
fails 1 'output channel a_velocity sample [0-9]+ would be infinite' rtw-integrate --method trapezoid --highpass 0 -i bigc.rtw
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
