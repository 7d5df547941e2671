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

# Every default --help shows (cli::Parser appends "(default X)" or "(default: words)" from the
# option's target) is stated the same way in the OPTIONS entry of that option in the man page,
# for each command of a program of commands too. The code's value is the truth.
command -v groff >/dev/null || die "groff is not installed (scripts/install-deps --test)"
/usr/bin/python3 - "$RTW_BIN" "$RTW_SOURCE/man" > defaults.txt <<'PY' || die "man page defaults differ from --help: $(cat defaults.txt)"
import os, re, subprocess, sys

bin_dir, man_dir = sys.argv[1], sys.argv[2]
lenient = set(sys.argv[3].split()) if len(sys.argv) > 3 else set()

def help_defaults(cmd):
    out = subprocess.run(cmd + ['--help'], capture_output=True, text=True, check=True).stdout
    entries, cur = [], None
    for line in out.split('\n'):
        if re.match(r'^  -', line):
            cur = [line[2:]]
            entries.append(cur)
        elif cur is not None and re.match(r'^ {28}\S', line):
            cur.append(line.strip())
        else:
            cur = None
    result = []
    for e in entries:
        first = e[0]
        left, text = (first[:26], first[26:]) if len(first) > 26 and first[25] == ' ' else (first, '')
        text = ' '.join([text.strip()] + e[1:]).strip()
        names = re.findall(r'(?:^|, )(--?[A-Za-z0-9][-A-Za-z0-9]*)', left.strip())
        at = text.rfind(' (default')
        if at < 0 or not text.endswith(')'):
            continue
        result.append((names, text[at + 1:]))
    commands = []
    m = re.search(r'^Commands: (.*) \(', out, re.M)
    if m:
        commands = m.group(1).split(', ')
    return result, commands

def man_entries(page):
    text = subprocess.run(['groff', '-man', '-Tascii', '-rLL=300n', '-rHY=0', page],
                          capture_output=True, text=True, check=True).stdout
    text = re.sub(r'.\x08', '', text)
    lines = text.split('\n')
    try:
        start = next(i for i, l in enumerate(lines) if l.strip() == 'OPTIONS' and not l.startswith(' '))
    except StopIteration:
        return []
    entries, cur = [], None
    for l in lines[start + 1:]:
        if l and not l.startswith(' '):
            break
        if re.match(r'^ {7}-', l):
            cur = [l.strip(), l.strip()]
            entries.append(cur)
        elif cur is not None and l.strip():
            cur[1] += ' ' + l.strip()
    return [(t, re.sub(r'\s+', ' ', b)) for t, b in entries]

bad = reported = checked = 0
for tool in sorted(os.listdir(bin_dir)):
    if not tool.startswith('rtw-'):
        continue
    path = os.path.join(bin_dir, tool)
    top, commands = help_defaults([path])
    runs = [([path], top, tool)] + [([path, c], help_defaults([path, c])[0], tool + ' ' + c)
                                    for c in commands]
    entries = man_entries(os.path.join(man_dir, tool + '.1'))
    for cmd, defaults, label in runs:
        for names, shown in defaults:
            checked += 1
            long = [n for n in names if n.startswith('--')] or names
            tag = re.compile(r'(^|[ ,])(' + '|'.join(map(re.escape, long)) + r')(?![-\w])')
            mine = [b for t, b in entries if tag.search(t)]
            if any(shown in b for b in mine):
                continue
            why = ('no OPTIONS entry for ' + long[0]) if not mine else 'its man entry does not say ' + shown
            msg = f'{label} {long[0]}: --help says {shown}; {why}'
            if tool in lenient:
                reported += 1
                print('not failed (another branch converts ' + tool + '): ' + msg, file=sys.stderr)
            else:
                bad += 1
                print('FAIL: ' + msg, file=sys.stderr)
print(f'{checked} defaults compared, {bad} wrong, {reported} reported for {" ".join(sorted(lenient))}')
sys.exit(1 if bad else 0)
PY
read -r compared _ < defaults.txt
[ "$compared" -ge 80 ] || die "only $compared defaults found in --help: $(cat defaults.txt)"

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

# The one output-channel policy of every program that derives a channel: by default the result
# is appended under a documented name and every input channel survives unchanged; --name names
# it; --replace puts it in place of its input channel; a name that exists is refused.
awk 'BEGIN { print "aba,position"; pi = 3.141592653589793;
  for (i = 0; i < 5334; i++) { t = i / 2667; printf "%.17g,%.17g\n", sin(2*pi*7*t), 5*t } }' > a.csv
awk 'BEGIN { print "profile,position"; pi = 3.141592653589793;
  for (i = 0; i < 5334; i++) { t = i / 2667; printf "%.17g,%.17g\n", 1e-4*sin(2*pi*3*t), 5*t } }' > u.csv
check rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -i a.csv -o a.rtw
check rtw-convert --from csv --rate 2667 --units 'm m' -i u.csv -o u.rtw
rtw-qcar params --example > q.txt
max_err() { rtw-compare "$@" --json | sed 's/.*"max_abs_error": \([^,]*\),.*/\1/'; }
# policy IN_FILE IN_CHANNEL DEFAULT_NAME TOOL...
policy() {
  local in=$1 ch=$2 name=$3; shift 3
  local names; names=$(rtw-info "$in" | sed -n 's/^ *names: //p')
  check "$@" -i "$in" -o def.rtw
  [ "$(rtw-info def.rtw | sed -n 's/^ *names: //p')" = "$names $name" ] ||
    die "$*: channels '$(rtw-info def.rtw | sed -n 's/^ *names: //p')', want '$names $name'"
  for c in $names; do
    [ "$(max_err def.rtw "$in" --channel "$c")" = 0 ] || die "$*: input channel $c changed"
  done
  check "$@" --name est -i "$in" -o named.rtw
  [ "$(rtw-info named.rtw | sed -n 's/^ *names: //p')" = "$names est" ] || die "$*: --name"
  [ "$(max_err named.rtw def.rtw --channels est "$name")" = 0 ] || die "$*: --name changed values"
  check "$@" --replace -i "$in" -o replaced.rtw
  [ "$(rtw-info replaced.rtw | sed -n 's/^ *names: //p')" = "$(echo "$names" | sed "s/\b$ch\b/$name/")" ] ||
    die "$*: --replace gave '$(rtw-info replaced.rtw | sed -n 's/^ *names: //p')'"
  [ "$(max_err replaced.rtw def.rtw --channel "$name")" = 0 ] || die "$*: --replace changed values"
  fails 2 'give --name or --replace' "$@" --name est --replace -i "$in" -o x.rtw
  no_file x.rtw
  fails 1 "channel 'position' already" "$@" --name position -i "$in" -o x.rtw
  no_file x.rtw
}
# (a.rtw is 2 s: the drift high-pass at 1 Hz, one period of it, rtw-integrate(1))
policy a.rtw aba aba_displacement rtw-integrate --times 2 --highpass 1 --no-trust --channel aba
policy a.rtw aba aba_velocity rtw-integrate --highpass 1 --no-trust --channel aba
policy u.rtw profile aba rtw-qcar simulate --params q.txt --method exact
policy a.rtw aba profile rtw-qcar invert --params q.txt --method exact --no-trust
# The trust companions follow the derived channel's name: NAME_valid after it, and after the
# input's channels with --replace (the companions are never put in place of an input).
check rtw-integrate --times 2 --channel aba --name est -i a.rtw -o tn.rtw
[ "$(rtw-info tn.rtw | sed -n 's/^ *names: //p')" = "aba position est est_valid" ] || die "companion of --name"
check rtw-integrate --times 2 --channel aba --replace -i a.rtw -o tr.rtw
[ "$(rtw-info tr.rtw | sed -n 's/^ *names: //p')" = "aba_displacement position aba_displacement_valid" ] ||
  die "companion with --replace: $(rtw-info tr.rtw | sed -n 's/^ *names: //p')"
M="$RTW_SOURCE/data/models/default.rtwm"
policy a.rtw aba profile rtw-cnn --model "$M" --encode --no-trust --channel aba
policy u.rtw profile aba_decoder rtw-cnn --model "$M" --decode --no-trust --channel profile
# --name names one channel: refused when several are derived.
sed '1s/.*/aba_left,aba_right/' a.csv > lr.csv
check rtw-convert --from csv --rate 2667 --units 'm/s^2 m/s^2' -i lr.csv -o lr.rtw
fails 2 '--name names one derived channel, but 2' rtw-integrate --name x -i lr.rtw -o x.rtw
no_file x.rtw
echo "conventions: ok ($n programs)"
