# Every program has a man page, every page renders without warnings, and the format pages exist.
source "$(dirname "$0")/lib.sh"
command -v groff >/dev/null || die "groff is not installed (scripts/install-deps --test)"
for tool in "$RTW_BIN"/rtw-*; do
  name=$(basename "$tool")
  [ -f "$RTW_SOURCE/man/$name.1" ] || die "no man page man/$name.1"
done
[ -f "$RTW_SOURCE/man/rtw-stream.5" ] || die "no man/rtw-stream.5"
for page in "$RTW_SOURCE"/man/*.[15]; do
  warnings=$(groff -man -ww -z -Tutf8 "$page" 2>&1) || die "$page: groff failed"
  [ -z "$warnings" ] || die "$page: $warnings"
  text=$(MANWIDTH=80 man -l "$page" 2>/dev/null | col -b) || die "man -l $page failed"
  echo "$text" | grep -q "^NAME" || die "$page has no NAME section"
  echo "$text" | grep -q "^DESCRIPTION" || die "$page has no DESCRIPTION section"
done
echo "man pages: ok"
