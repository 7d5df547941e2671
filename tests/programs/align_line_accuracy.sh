# rtw-align on a long journey (rtw-synth --line 8: 22 minutes, two surveyed segments of 200 and
# 500 m at 1.9 and 5.75 km), through the README's chain with the study's alignment options
# (data/steps.mk's STEP_pre and STEP_align) and every segment's reference: each pass is aligned
# with no frame moving backwards and no low confidence, within the worst that the default data
# set's short journeys achieve (docs/study.md, the alignment table: 8.0 mm RMS of position,
# 0.0219 mm RMS of profile, mean of the rails). The same vehicle, sensor, GNSS errors and speeds on
# segments at least as long as theirs: a long journey must not align worse. Label slow.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
check rtw-synth --out ds --line 8 --threads 2
rtw-info ds/journey_01.rtw | grep -q "format: f64" || die "--line journey not in f64"
[ "$(ls ds/reference_*.rtw | wc -l)" = 2 ] || die "expected two segments: $(ls ds)"
align=$(printf 'print:\n\t@echo $(ALIGN)\n' | make -s --no-print-directory -f "$RTW_SOURCE/data/steps.mk" -f - print)
[ -n "$align" ] || die "no ALIGN in data/steps.mk"
# shellcheck disable=SC2086
"$RTW_SOURCE/data/align_line.sh" \
  --check "--max-position-rms-mm 8.0 --max-profile-rms-mm 0.0219 --require-confident" \
  ds out --bandpass 1 1000 $align >table.txt 2>err.txt || die "$(cat table.txt err.txt)"
cat table.txt
[ "$(grep -c ' aligned ' table.txt)" = 2 ] || die "not every segment aligned: $(cat table.txt)"
exit 0
