# Conventions every program keeps: --help and --version, usage errors exit 2, a full disk is an
# error (exit 1), and a failed run leaves no output file.
source "$(dirname "$0")/lib.sh"
n=0
for tool in "$RTW_BIN"/rtw-*; do
  name=$(basename "$tool")
  [ -x "$tool" ] || continue
  n=$((n + 1))
  out=$("$tool" --help) || die "$name --help exited $?"
  echo "$out" | grep -q "^Usage: $name" || die "$name --help has no usage line"
  echo "$out" | grep -q "Exit status: 0 success, 1 bad data" || die "$name --help lacks exit codes"
  [ "$("$tool" --version)" = "$name (rtw) $(cat "$RTW_SOURCE/VERSION")" ] || die "$name --version"
  fails 2 "unknown option '--no-such-option'" "$tool" --no-such-option
  "$tool" --help > /dev/full 2>/dev/null && die "$name --help > /dev/full exited 0"
done
[ "$n" -ge 3 ] || die "found only $n programs in $RTW_BIN"

# Writing to a full device is an error, never a silent success.
printf 'a\n1\n2\n' > in.csv
fails 1 'stdout: write failed: No space left on device' sh -c 'rtw-convert --from csv --rate 1 < in.csv > /dev/full'
rtw-convert --from csv --rate 1 < in.csv > s.rtw
fails 1 'stdout: write failed' sh -c 'rtw-info s.rtw > /dev/full'
# A failed run with -o leaves neither the file nor a temporary one; an existing file survives.
printf 'a\n1\nx\n' > bad.csv
fails 1 'line 3' rtw-convert --from csv --rate 1 -i bad.csv -o out.rtw
no_file out.rtw
cp s.rtw keep.rtw
fails 1 'line 3' rtw-convert --from csv --rate 1 -i bad.csv -o keep.rtw
same s.rtw keep.rtw
fails 1 'cannot create' rtw-convert --from csv --rate 1 -i in.csv -o /nonexistent/out.rtw
echo "conventions: ok ($n programs)"
