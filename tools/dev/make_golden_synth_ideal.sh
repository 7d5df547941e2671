#!/bin/sh
# Records tests/data/synth_ideal_sensor.sha256 from rtw-synth as it was before the IEPE sensor
# (commit 3842af5): builds that commit's rtw-synth and rtw-convert in a temporary worktree and
# hashes a small data set, so tests/programs/synth_sensor.sh can check that --sensor ideal
# reproduces it bit for bit. Usage: tools/dev/make_golden_synth_ideal.sh (from the repository).
set -eu
commit=3842af5
out=$(pwd)/tests/data/synth_ideal_sensor.sha256
tmp=$(mktemp -d)
trap 'git worktree remove --force "$tmp/src" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git worktree add --detach "$tmp/src" "$commit" >/dev/null
cmake -S "$tmp/src" -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/build" --target rtw-synth rtw-convert >/dev/null
bin=$tmp/build/tools
"$bin/rtw-synth" --out "$tmp/ds" --length 10 --journeys 3 --rate 2000 --seed 5
cd "$tmp/ds"
rows=$(grep -c '' truth/parameters.csv)
{
  echo "# rtw-synth --out DIR --length 10 --journeys 3 --rate 2000 --seed 5, before the IEPE sensor (commit $commit):"
  echo "# sha256 of 'rtw-convert --to raw --format f64' of each stream, sha256 of each CSV (parameters.csv: its first rows)"
  echo "# parameters.csv rows: $rows"
  for f in journey_01.rtw journey_02.rtw journey_03.rtw reference.rtw truth/profile.rtw truth/journey_01.rtw; do
    printf '%s %s\n' "$("$bin/rtw-convert" --to raw --format f64 <"$f" | sha256sum | cut -c1-64)" "$f"
  done
  for f in manifest.csv truth/defects.csv truth/journeys.csv; do
    printf '%s %s\n' "$(sha256sum <"$f" | cut -c1-64)" "$f"
  done
  printf '%s %s\n' "$(head -n "$rows" truth/parameters.csv | sha256sum | cut -c1-64)" truth/parameters.csv
} >"$out"
echo "wrote $out"
