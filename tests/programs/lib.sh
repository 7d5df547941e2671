# Helpers for the program tests. Each test script sources this, then runs commands with
# `check` / `fails`; the first failed expectation ends the script with status 1.
set -u
export PATH="$RTW_BIN:$PATH"
export LC_ALL=C
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

die() { echo "FAIL: $*" >&2; exit 1; }

# check CMD...: CMD must exit 0.
check() { "$@" 2>"$WORK/stderr" || die "'$*' exited $? ($(cat "$WORK/stderr"))"; }

# fails CODE PATTERN CMD...: CMD must exit CODE with one stderr line matching PATTERN (grep -E)
# in the form "rtw-NAME: error: ...".
fails() {
  local code=$1 pattern=$2; shift 2
  local got=0
  "$@" >"$WORK/stdout" 2>"$WORK/stderr" || got=$?
  [ "$got" = "$code" ] || die "'$*' exited $got, expected $code (stderr: $(cat "$WORK/stderr"))"
  [ "$(wc -l <"$WORK/stderr")" = 1 ] || die "'$*': expected one line on stderr, got: $(cat "$WORK/stderr")"
  grep -qE "^rtw-[a-z]+: error: " "$WORK/stderr" || die "'$*': stderr not in 'rtw-NAME: error:' form: $(cat "$WORK/stderr")"
  grep -qE -- "$pattern" "$WORK/stderr" || die "'$*': stderr '$(cat "$WORK/stderr")' does not match '$pattern'"
}

# same FILE_A FILE_B: byte-identical.
same() { cmp -s "$1" "$2" || die "$1 and $2 differ"; }

# no_file PATH: PATH (and any temporary sibling) does not exist.
no_file() {
  [ ! -e "$1" ] || die "$1 exists"
  ! ls "$1".tmp.* >/dev/null 2>&1 || die "temporary file $1.tmp.* left behind"
}

# stream HEADER_LINES...: an RTW stream with the given header lines and no samples, on stdout.
stream() { printf 'RTW1\n'; for l in "$@"; do printf '%s\n' "$l"; done; printf '\n'; }
