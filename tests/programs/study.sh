# The study end to end, training included, on a scaled-down data set (short segment, few
# journeys, few epochs): every table cell a finite number, the physics term making the physics
# ABA right, and a second run with the same seed bit-identical. (tests/programs/demo.sh checks
# the README's claims on the full data set with the shipped models.)
source "$(dirname "$0")/lib.sh"
small=(BIN="$RTW_BIN" OUT="$WORK/out" SEED=3 SYNTH="--length 60 --journeys 6" EPOCHS=${STUDY_EPOCHS:-20})
make -s -C "$RTW_SOURCE/data" "${small[@]}" study > summary.txt 2> make.err || die "make study failed: $(tail -5 make.err)"
csv="$WORK/out/study/results/summary.csv"
[ -f "$csv" ] || die "no summary.csv"
/usr/bin/python3 - "$csv" <<'PY' || die "summary: $(cat "$csv")"
import csv, math, sys
rows = {r["method"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert set(rows) == {"dint", "dint_sensor", "qcar", "smooth", "smooth_oo", "cnn_nophys", "cnn", "wiener", "fwd_d2", "fwd_qcar",
                     "fwd_wiener", "oracle"}, rows.keys()
# The cells each row must have, every one a finite number (a "-" elsewhere); any value given is finite.
profile = [k for k in rows["dint"] if k.startswith(("ref_", "truth_"))]
need = {m: profile for m in ("dint", "dint_sensor", "qcar", "smooth", "smooth_oo", "wiener", "oracle")}
need.update({m: profile + ["decoder_all", "decoder_pct", "physics_all"] for m in ("cnn", "cnn_nophys")})
need.update({m: ["forward_all", "forward_pct"] for m in ("fwd_d2", "fwd_qcar", "fwd_wiener")})
for m, r in rows.items():
    for k, v in r.items():
        if k == "method":
            continue
        if v == "":
            assert k not in need[m], (m, k)
        else:
            assert math.isfinite(float(v)), (m, k, v)
# The physics term is what makes the physics ABA right (paper, section 4).
assert float(rows["cnn"]["physics_all"]) < float(rows["cnn_nophys"]["physics_all"]), rows
PY
for f in fig5_train fig6_test fig7_test_nophys fig8_test_smooth; do
  [ "$(head -c 4 "$WORK/out/study/results/$f.png" | od -An -tx1 | tr -d ' ')" = 89504e47 ] || die "$f.png"
done
# Same seed, same options: the same bytes (the training logs, which hold times, aside).
mv "$WORK/out" "$WORK/first"
make -s -C "$RTW_SOURCE/data" "${small[@]}" study > /dev/null 2> make.err || die "second run failed"
diff -r -q -x "*.log" "$WORK/first" "$WORK/out" > diff.txt || die "runs differ: $(head -5 diff.txt)"
echo "study: ok"
