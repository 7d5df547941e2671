#!/bin/bash
# The data set rtw-defects' defaults were chosen on: rtw-synth seed 2 with six journeys (a track
# of its own, none of the study's journeys), pre-processed like the study (data/Makefile), then
# rtw-defects at the thresholds given, scored against its truth/defects.csv like the study.
#   bench/condition_tune.sh BUILD_DIR [THRESHOLD...]      (default thresholds: 5 6 8)
set -euo pipefail
build=$(realpath "${1:?usage: bench/condition_tune.sh BUILD_DIR [THRESHOLD...]}")
shift
thresholds=("${@:-5 6 8}")
src=$(cd "$(dirname "$0")/.." && pwd)
out=${RTW_TUNE_DIR:-/tmp/rtw-condition-tune}
export PATH="$build/tools:$PATH"
make -s -C "$src/data" BIN="$build/tools" OUT="$out" SEED=2 SYNTH="--journeys 6" "$out/synth/manifest.csv" >/dev/null
for j in 01 02 03 04 05 06; do
  make -s -C "$src/data" BIN="$build/tools" OUT="$out" SEED=2 SYNTH="--journeys 6" "$out/aligned/$j.rtw" >/dev/null
done
for t in ${thresholds[@]}; do
  d="$out/threshold_$t"
  mkdir -p "$d/aba"
  for j in 01 02 03 04 05 06; do rtw-defects --threshold "$t" "$out/aligned/$j.rtw" -o "$d/aba/$j.csv"; done
  rtw-defects --threshold "$t" "$out"/aligned/0?.rtw -o "$d/aba/fused.csv"
  rtw-defects --threshold "$t" --channel profile_left --channel profile_right "$out/synth/truth/profile.rtw" -o "$d/truth.csv"
  /usr/bin/python3 "$src/data/condition_score.py" --manifest "$out/synth/manifest.csv" \
    --truth "$out/synth/truth/defects.csv" --aba "$d/aba" --left-once "true profile=$d/truth.csv" \
    --split all --csv "$d/score.csv" -o "$d/score.md"
  echo "== --threshold $t"
  grep '^| ABA, both rails\|^| true profile' "$d/score.md" | cut -d'|' -f2-7
done
