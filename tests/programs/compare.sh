# rtw-compare: error measures over the common span, checked against exact values.
source "$(dirname "$0")/lib.sh"
printf 'p\n1\n2\n3\n4\n5\n' | rtw-convert --from csv --rate 10 > a.rtw
# b starts one sample later (start 0.1) and differs by +1 except one sample by +3.
printf 'p\n3\n4\n7\n6\n' | rtw-convert --from csv --rate 10 --start 0.1 > b.rtw
out=$(rtw-compare a.rtw b.rtw --json)
/usr/bin/python3 -c '
import json, sys, math
r = json.loads(sys.argv[1])[0]
# common span: a = 2 3 4 5, b = 3 4 7 6 -> errors -1 -1 -3 -1
assert r["count"] == 4, r
assert math.isclose(r["rmse"], math.sqrt(12 / 4)), r
assert math.isclose(r["mae"], 1.5) and r["max_abs_error"] == 3, r
a, b = [2, 3, 4, 5], [3, 4, 7, 6]
ma, mb = sum(a) / 4, sum(b) / 4
cov = sum((x - ma) * (y - mb) for x, y in zip(a, b))
corr = cov / math.sqrt(sum((x - ma) ** 2 for x in a) * sum((y - mb) ** 2 for y in b))
assert math.isclose(r["correlation"], corr, rel_tol=1e-12), (r, corr)
assert math.isclose(r["rms_a"], math.sqrt(sum(x * x for x in a) / 4)), r
' "$out" || die "compare values: $out"
rtw-compare a.rtw b.rtw | grep -q '^p p 4 ' || die "text output"
# --channels picks differently named channels
printf 'u,v\n1,1\n2,2\n' | rtw-convert --from csv --rate 10 > uv.rtw
printf 'w\n1\n2\n' | rtw-convert --from csv --rate 10 > w.rtw
rtw-compare uv.rtw w.rtw --channels v w | grep -q '^v w 2 0 0 0 ' || die "--channels"
fails 1 "no channel 'zz'" rtw-compare uv.rtw w.rtw --channel zz
fails 1 'no channel name in common' rtw-compare uv.rtw w.rtw
printf 'p\n1\n2\n' | rtw-convert --from csv --rate 20 > r20.rtw
fails 1 'rates differ' rtw-compare a.rtw r20.rtw
printf 'p\n1\n2\n' | rtw-convert --from csv --rate 10 --domain space > sp.rtw
fails 1 'domains differ' rtw-compare a.rtw sp.rtw
printf 'p\n1\n2\n' | rtw-convert --from csv --rate 10 --start 0.05 > half.rtw
fails 1 'offset by' rtw-compare a.rtw half.rtw
printf 'p\n1\n2\n' | rtw-convert --from csv --rate 10 --start 100 > far.rtw
fails 1 'no common span' rtw-compare a.rtw far.rtw
printf 'p\n1\nnan\n' | rtw-convert --from csv --rate 10 > nan.rtw
fails 1 'nan.rtw: channel p sample 1 is NaN' rtw-compare a.rtw nan.rtw
fails 2 'missing A B' rtw-compare a.rtw
# --within: only where a third stream has frames (here 0.25..0.45 s of a 10 Hz grid: 3 frames,
# the ends included); samples outside differ wildly, inside by 1.
printf 'p\n0\n0\n0\n5\n6\n7\n0\n0\n' | rtw-convert --from csv --rate 10 > wa.rtw
printf 'p\n0\n0\n0\n4\n5\n6\n9\n9\n' | rtw-convert --from csv --rate 10 > wb.rtw
printf 'p\n0\n0\n0\n' | rtw-convert --from csv --rate 10 --start 0.3 > span.rtw
rtw-compare wa.rtw wb.rtw --within span.rtw --json | grep -q '"count": 3, "rmse": 1,' ||
  die "--within: $(rtw-compare wa.rtw wb.rtw --within span.rtw --json)"
printf 'p\n0\n' | rtw-convert --from csv --rate 10 --start 5 > late.rtw
fails 1 'no common span' rtw-compare wa.rtw wb.rtw --within late.rtw
# Validity companions: only the samples valid in both are scored (A: sample 2 invalid, its value
# garbage, sample 4's validity NaN; B: sample 1 invalid), so samples 0 3 5 of 6: errors -1 0 0.
printf 'p,p_valid,p_sd\n1,1,nan\n2,1,0.1\nnan,0,nan\n4,1,0.1\n5,nan,0.1\n6,1,0.1\n' |
  rtw-convert --from csv --rate 10 > va.rtw
printf 'p,p_valid\n2,1\n2,0\n9,1\n4,1\n7,1\n6,1\n' | rtw-convert --from csv --rate 10 > vb.rtw
out=$(rtw-compare va.rtw vb.rtw --json)
/usr/bin/python3 -c '
import json, sys, math
r = json.loads(sys.argv[1])
assert len(r) == 1 and r[0]["channel_a"] == "p", r  # the companions are not compared
r = r[0]
assert r["count"] == 3 and r["valid_frames"] == 3 and r["valid_fraction"] == 0.5, r
assert math.isclose(r["rmse"], math.sqrt(1 / 3)) and r["max_abs_error"] == 1, r
' "$out" || die "compare over valid samples: $out"
rtw-compare va.rtw vb.rtw | head -1 | grep -q ' rms_b valid_fraction$' || die "valid_fraction column"
rtw-compare va.rtw vb.rtw | grep -q '^p p 3 .* 0.5$' || die "valid fraction text: $(rtw-compare va.rtw vb.rtw)"
# only A's companion: B's invalid sample 1 is scored now; a plain B against A
rtw-compare va.rtw a.rtw --channel p --json | grep -q '"count": 3, .*"valid_fraction": 0.6' ||
  die "A's companion only: $(rtw-compare va.rtw a.rtw --channel p --json)"
# without companions the table has no valid_fraction
rtw-compare a.rtw b.rtw | head -1 | grep -q ' rms_b$' || die "plain header"
rtw-compare a.rtw b.rtw --json | grep -q valid && die "plain JSON has valid keys"
printf 'p,p_valid\n1,0\n2,nan\n' | rtw-convert --from csv --rate 10 > noval.rtw
fails 1 'noval.rtw: no sample of the compared span \(2 frames\) is valid by p_valid' \
  rtw-compare noval.rtw a.rtw --channel p
printf 'p,p_valid\n1,1\nnan,1\n' | rtw-convert --from csv --rate 10 > badval.rtw
fails 1 'badval.rtw: channel p sample 1 is NaN' rtw-compare badval.rtw a.rtw --channel p
echo "compare: ok"
