# rtw-plot reduces each series as it reads it: its peak memory is the same for 2 and
# 10 minutes of a 20 625 Hz recording (tools/dev/long_recording.py: aba_left, aba_right,
# position, speed; 2.5 M and 12.4 M frames), two channels drawn, from a file (the exact column
# envelope: the x span is known from the file's size), from standard input (the grid of bins that
# doubles) and with --range. Most of the peak (about 63 MB) is the libraries (OpenCV); the
# series held whole, as before, took 165 MB and 629 MB.
source "$(dirname "$0")/lib.sh"

declare -A kb
# peak NAME LEN CMD...: runs CMD and records its peak resident set in KB.
peak() {
  local name=$1 len=$2
  shift 2
  /usr/bin/time -f %M -o peak.txt "$@" 2>err.txt || die "$name ($len min): $* failed: $(cat err.txt)"
  kb[$name,$len]=$(tail -1 peak.txt)
  [ "$(head -c 8 $name.png | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ] || die "$name: not a PNG"
}
for len in 2 10; do
  python3 "$RTW_SOURCE/tools/dev/long_recording.py" $((len * 60)) 20625 j.rtw || die "generator"
  peak file $len rtw-plot -o file.png j.rtw:aba_left:left j.rtw:aba_right:right --panel j.rtw:speed
  peak stdin $len sh -c 'rtw-plot -o stdin.png -:aba_left:left -:aba_right:right --panel -:speed < j.rtw'
  peak range $len rtw-plot -o range.png --range 30 90 j.rtw:aba_left:left j.rtw:aba_right:right
  rm j.rtw
done
for name in file stdin range; do
  short=${kb[$name,2]} long=${kb[$name,10]}
  echo "$name: peak RSS $short kB (2 min), $long kB (10 min)"
  /usr/bin/python3 -c "import sys; s, l = int(sys.argv[1]), int(sys.argv[2]); sys.exit(0 if l < 1.2 * s else 1)" "$short" "$long" \
    || die "rtw-plot ($name): peak memory grows with the recording: $short kB for 2 min, $long kB for 10 min"
done
echo "plot_memory: ok"
