# The study's main job (make demo): the pipeline on the default data set with the shipped models
# (no training). Checks the claims docs/study.md makes from it: every cell finite, the order of the
# profile RMSEs (the physics-informed CNN at or below the Wiener filter, the oracle below the
# others), the scores against the trolley equal to those against the truth (the drift
# alignment), the physics term making the physics ABA right, the decoder's ABA better than the
# forward predictions, and the tables of docs/study.md and docs/condition.md are this run's.
source "$(dirname "$0")/lib.sh"
make -s -C "$RTW_SOURCE/data" -j2 BIN="$RTW_BIN" OUT="$WORK/out" demo > out.txt 2> make.err \
  || die "make demo failed: $(tail -5 make.err)"
grep -q "^figures: .*fig6_test.png" out.txt || die "no figure paths printed"
/usr/bin/python3 - "$WORK/out/demo/results/summary.csv" <<'PY' || die "summary: $(cat "$WORK/out/demo/results/summary.csv")"
import csv, math, sys
rows = {r["method"]: r for r in csv.DictReader(open(sys.argv[1]))}
for m, r in rows.items():
    for k, v in r.items():
        if k != "method" and v != "":
            assert math.isfinite(float(v)), (m, k, v)
# docs/study.md's claims: the physics-informed CNN at or below the Wiener filter against the trolley
# and the truth (to the table's 3 decimals); the Wiener filter below double integration and the
# quarter car; the oracle (the Wiener filter fitted with hindsight on the test journeys) below
# every method but the CNNs, and the Wiener filter within 15 % of it; the decoder's ABA below
# every forward prediction.
ref = {m: float(r["ref_all"]) for m, r in rows.items() if r["ref_all"]}
truth = {m: float(r["truth_all"]) for m, r in rows.items() if r["truth_all"]}
r3 = lambda v: round(1e3 * v)
assert r3(ref["cnn"]) <= r3(ref["wiener"]), f"CNN {ref['cnn']} mm is above Wiener {ref['wiener']} mm"
assert r3(truth["cnn"]) <= r3(truth["wiener"]), (truth["cnn"], truth["wiener"])
for m in ("dint", "qcar"):
    assert ref["wiener"] < ref[m], f"Wiener {ref['wiener']} mm is not below {m} {ref[m]} mm"
for m in ("dint", "qcar", "wiener"):
    assert ref["oracle"] < ref[m], f"the oracle {ref['oracle']} mm is not below {m}"
assert ref["wiener"] < 1.15 * ref["oracle"], (ref["wiener"], ref["oracle"])
for m in ("fwd_d2", "fwd_qcar", "fwd_wiener"):
    assert float(rows["cnn"]["decoder_all"]) < float(rows[m]["forward_all"]), (m, rows[m])
# With the drift alignment the scores against the trolley equal those against the truth (to 10 %).
for m, r in rows.items():
    if r["truth_all"]:
        assert abs(float(r["ref_all"]) - float(r["truth_all"])) < 0.1 * float(r["truth_all"]), (m, r)
assert float(rows["cnn"]["physics_all"]) < 0.1 * float(rows["cnn_nophys"]["physics_all"]), rows
PY
# docs/study.md's error-by-band claims (to the table's 3 decimals): the Wiener filter at or below
# double integration and the quarter car in every band, the oracle at or below it; the
# physics-informed CNN below the Wiener filter at 5-10 Hz (the sleeper passing) and nowhere above
# it by more than 0.002 mm; the second derivative's forward error lies almost all (90 %) at 100-1000 Hz.
/usr/bin/python3 - "$WORK/out/demo/results/bands.csv" <<'PY' || die "bands: $(cat "$WORK/out/demo/results/bands.csv")"
import csv, sys
rows = {r["method"]: r for r in csv.DictReader(open(sys.argv[1]))}
v = lambda m, b: round(1e3 * float(rows[m][b]))
for band in (k for k in rows["wiener"] if k != "method"):
    for m in ("dint", "qcar"):
        assert v("wiener", band) <= v(m, band), (band, m)
    assert v("oracle", band) <= v("wiener", band), band
    assert v("cnn", band) <= v("wiener", band) + 2, band
assert v("cnn", "5-10 Hz") < v("wiener", "5-10 Hz")
d2 = float(rows["fwd_d2"]["100-1000 Hz"])
assert d2 ** 2 > 0.9 * sum(float(rows["fwd_d2"][b]) ** 2 for b in rows["fwd_d2"] if b != "method"), rows["fwd_d2"]
PY
# The error spectra figure (make spectra): every method's spectrum finite.
make -s -C "$RTW_SOURCE/data" -j2 BIN="$RTW_BIN" OUT="$WORK/out" spectra > spectra.txt 2> spectra.err \
  || die "make spectra failed: $(tail -5 spectra.err)"
grep -q "^figure: .*fig_error_spectra.png" spectra.txt || die "no error spectra figure"
/usr/bin/python3 - "$WORK/out/demo/results/error_spectra.csv" <<'PY' || die "error spectra"
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) > 3000 and all(math.isfinite(float(v)) for r in rows for v in r.values()), len(rows)
PY
# docs/study.md shows this table as measured.
table=$(grep '^|' "$WORK/out/demo/results/summary.md")
shown=$(sed -n '/^<!-- study table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/study.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/study.md's table is not this run's: $table"
# docs/trust.md's table is this run's (results/trust.md, results/trust.csv), and its claims:
# every method's estimate valid on most of the moving part, no valid sample's error above 10 x
# its SD, and the +-1.645 SD band covering 80-95 % of the valid samples.
table=$(grep '^|' "$WORK/out/demo/results/trust.md")
shown=$(sed -n '/^<!-- trust table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/trust.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/trust.md's table is not this run's: $table"
/usr/bin/python3 - "$WORK/out/demo/results/trust.csv" <<'PY' || die "trust: $(cat "$WORK/out/demo/results/trust.csv")"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert {r["method"] for r in rows} == {"dint", "dint_sensor", "qcar", "smooth", "smooth_oo", "cnn_nophys", "cnn", "wiener", "oracle"}
for r in rows:
    v = {k: float(x) for k, x in r.items() if k != "method"}
    assert v["valid_fraction"] >= 0.8, r
    assert v["max_error_sd"] <= 10, r
    assert 0.80 <= v["coverage90"] <= 0.95, r
PY
# ... and rtw-align's table of both modes (make alignment), in which the drift mode beats the
# rigid shift on every journey.
make -s -C "$RTW_SOURCE/data" -j2 BIN="$RTW_BIN" OUT="$WORK/out" alignment > align.txt 2> align.err \
  || die "make alignment failed: $(tail -5 align.err)"
grep -q "^figure: .*fig_drift.png" align.txt || die "no drift figure"
[ -s "$WORK/out/demo/results/fig_drift.png" ] || die "the drift figure is empty or missing"
table=$(grep '^|' "$WORK/out/demo/results/alignment.md")
shown=$(sed -n '/^<!-- alignment table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/study.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/study.md's alignment table is not this run's: $table"
echo "$table" | awk -F'|' 'NR > 2 && $2 !~ /all/ && !($5 + 0 < $7 + 0) { bad = 1 } END { exit bad }' \
  || die "drift mode not better than rigid everywhere: $table"
# The targets, on every journey: residual position error at most 20 mm RMS, the aligned
# trolley profile within 0.025 mm RMS of the truth (mean of both rails).
echo "$table" | awk -F'|' 'NR > 2 && $2 !~ /all/ && !($5 + 0 <= 20 && $9 + 0 <= 0.025) { bad = 1 } END { exit bad }' \
  || die "a journey misses 20 mm or 0.025 mm: $table"
# The vehicle's phase delay the study gives rtw-align is what the calibration on the training and
# validation journeys measures.
cal=$(make -s -C "$RTW_SOURCE/data" BIN="$RTW_BIN" OUT="$WORK/out" calibration) || die "make calibration failed"
grep -q -- "--phase-delay $cal " "$RTW_SOURCE/data/steps.mk" || die "steps.mk's phase delay is not the calibration's: $cal"
# The condition part: docs/condition.md's defect and roughness tables are this run's, and the claims
# made from them hold (every dipped joint found on single journeys; the fused list kept to the
# defects seen on half the passes more precise than the whole fused list).
make -s -C "$RTW_SOURCE/data" -j2 BIN="$RTW_BIN" OUT="$WORK/out" condition > cond.txt 2> cond.err \
  || die "make condition failed: $(tail -5 cond.err)"
grep -q "^figures: .*roughness_test.png" cond.txt || die "no condition figure paths printed"
table=$(grep '^|' "$WORK/out/demo/results/condition.md")
shown=$(sed -n '/^<!-- condition full -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/condition.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/condition.md's tables are not this run's: $table"
/usr/bin/python3 - "$WORK/out/demo/results/defects.csv" <<'PY' || die "condition claims: $(cat "$WORK/out/demo/results/defects.csv")"
import csv, sys
rows = {(r["source"], r["lists"]): r for r in csv.DictReader(open(sys.argv[1]))}
each = rows[("ABA, both rails", "each alone, all 10")]
assert float(each["recall dipped_joint"]) == 1.0, each
fused = rows[("ABA, both rails", "10 fused")]
half = rows[("ABA, both rails", "10 fused, seen on half the passes or more")]
assert float(half["precision"]) > float(fused["precision"]), (half, fused)
PY
# ... the roughness from the ABA (docs/condition.md's roughness aba table), with the claims made of
# it: every band from 400 to 50 mm within 2 dB of the truth at every speed, its interval covering
# the truth in 80 % of band-sections there, and closer to the truth than the CNN's spectrum in
# every band below 100 mm it carries.
table=$(grep '^|' "$WORK/out/demo/results/roughness_aba.md")
shown=$(sed -n '/^<!-- roughness aba table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/condition.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/condition.md's roughness aba table is not this run's: $table"
/usr/bin/python3 - "$WORK/out/demo/results/roughness_error.csv" <<'PY' || die "roughness claims"
import csv, math, sys
rows = {(r["speed_class"], r["wavelength"], r["method"]): r for r in csv.DictReader(open(sys.argv[1]))}
aba = {k[:2]: r for k, r in rows.items() if k[2] == "ABA (spectral)"}
for (cls, wl), r in aba.items():
    mean, cnn = float(r["mean_db"]), float(rows[(cls, wl, "CNN")]["mean_db"])
    if 0.05 <= float(wl) <= 0.4:
        assert abs(mean) <= 2 and float(r["coverage"]) >= 0.8, (cls, wl, r)
    if float(wl) < 0.1 and not math.isnan(mean):
        assert abs(mean) < abs(cnn), (cls, wl, mean, cnn)
PY
# ... and its section indices (docs/condition.md's indices table), with the claims made of them:
# in 1-3 m the best method's section RMS within 15 % and its peak within 20 % of the truth's.
table=$(grep '^|' "$WORK/out/demo/results/indices.md")
shown=$(sed -n '/^<!-- indices table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/condition.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/condition.md's indices table is not this run's: $table"
/usr/bin/python3 - "$WORK/out/demo/results/indices_error.csv" <<'PY' || die "indices claims"
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["speed_kmh"] == "all"]
best = lambda index: min(float(r["mean_rel_error_pct"]) for r in rows if r["index"] == index)
assert best("rms_1-3m_mm") <= 15 and best("peak_1-3m_mm") <= 20, (best("rms_1-3m_mm"), best("peak_1-3m_mm"))
PY
# The track map (make map): docs/map.md's table is this run's, and its claims hold: every pass
# registered, ten CNN passes fused by rtw-map to at most 0.75 of one pass's error and within
# 2 % of their plain mean at the true positions, the oracle's weights below both.
make -s -C "$RTW_SOURCE/data" BIN="$RTW_BIN" OUT="$WORK/out" map > map.txt 2> map.err \
  || die "make map failed: $(tail -5 map.err)"
grep -q "^figure: .*fig_map.png" map.txt || die "no map figure"
table=$(grep '^|' "$WORK/out/demo/results/map.md")
shown=$(sed -n '/^<!-- map table -->/,/^<!-- end -->/p' "$RTW_SOURCE/docs/map.md" | grep '^|')
[ "$table" = "$shown" ] || die "docs/map.md's table is not this run's: $table"
/usr/bin/python3 - "$WORK/out/demo/results/map.csv" <<'PY' || die "map claims: $(cat "$WORK/out/demo/results/map.csv")"
import csv, sys
rows = {(r["method"], int(r["passes"])): r for r in csv.DictReader(open(sys.argv[1]))}
assert all(int(r["left_out"]) == 0 for r in rows.values()), rows
ten = rows[("cnn", 10)]
fused, plain, oracle = (float(ten[k]) for k in ("fused_mm", "plain_true_mm", "oracle_weights_mm"))
assert float(ten["fused_over_single"]) <= 0.75 and abs(fused / plain - 1) < 0.02, ten
assert oracle < min(fused, plain), ten
PY
/usr/bin/python3 - "$WORK/out/demo/results/map_changes.csv" <<'PY' || die "change claims: $(cat "$WORK/out/demo/results/map_changes.csv")"
import csv, sys
cnn = next(r for r in csv.DictReader(open(sys.argv[1])) if r["method"] == "cnn")
assert float(cnn["false_per_km"]) <= 1 and float(cnn["precision"]) >= 0.9, cnn
assert float(cnn["recall_0.2mm_up"]) >= 0.8 and float(cnn["recall_0.1mm"]) < 0.5, cnn
PY
echo "demo: ok"
