# workflow/Snakefile on one machine: it runs data/Makefile's commands (both read data/steps.mk;
# here the two engines' dry runs are compared command for command), refuses bad manifests with
# one clear line, handles a recording without a reference, and its view of the archive holds the
# numbers of the scores it was made from. tests/programs/workflow_slurm.sh runs it on Slurm.
source "$(dirname "$0")/lib.sh"
export PYTHONPATH="$RTW_SOURCE/python"
command -v snakemake >/dev/null || { echo "SKIP: snakemake not installed (scripts/install-deps --test)"; exit 77; }
/usr/bin/python3 -c "import numpy" 2>/dev/null || { echo "SKIP: python3-numpy not installed"; exit 77; }
SRC=$RTW_SOURCE
synth=(--seed 4 --length 20 --journeys 4 --rate 5000)
mkdir -p "$WORK/out"
check rtw-synth --out "$WORK/out/synth" "${synth[@]}" --threads 2

# 1. The same commands. data/Makefile's demo (test journeys, shipped models) against the workflow
#    over the same recordings, named as Make names them (journey column), in its layout. The
#    study-only rows (Wiener filter, forward direction, error by band, the trust rows: their
#    calibration and the estimates with its SD model) are not in the
#    workflow yet and are left out.
make -s -n -C "$SRC/data" BIN="$RTW_BIN" OUT="$WORK/out" SYNTH="${synth[*]}" demo > make.txt 2> make.err \
  || die "make -n failed: $(tail -3 make.err)"
awk -F, 'BEGIN { print "journey,path,vehicle,axle,date,direction,reference,split,truth,truth_profile" }
  NR > 1 { printf "%s,%s,loco1,1,2026-02-%s,%s,reference.rtw,%s,truth/journey_%s.rtw,truth/profile.rtw\n", $1, $2, $1, $3, $6, $1 }' \
  "$WORK/out/synth/manifest.csv" > "$WORK/out/synth/recordings.csv"
smk=(snakemake -s "$SRC/workflow/Snakefile" --config manifest="$WORK/out/synth/recordings.csv" bin="$RTW_BIN"
     sensor=../out/synth/sensor.txt)
mkdir wf
(cd wf && "${smk[@]}" -n -p > ../smk.txt 2> ../smk.err) || die "snakemake -n failed: $(tail -3 smk.err)"
# Make's paths to the workflow's: its run folder and OUT are the working directory, the data set
# is where the manifest is, the shipped models are found from data/. The rows the workflow does
# not run are left out: the Wiener filters, the sensor row (an archive has no sensor file yet)
# and the smoothers' (the prior file of (i) is the study's; (j) is not in the workflow yet), est/,
# trust/ and pieces/ alike.
sed -e "s|$WORK/out/demo/||g; s|$WORK/out/synth/|../out/synth/|g; s|$WORK/out/||g" \
    -e "s|qcar.params|qcar/loco1.params|g; s| models/| $SRC/data/models/|g" make.txt \
  | grep '^rtw-' | grep -v '^rtw-synth\|^rtw-plot\|--both --channel aba_right' \
  | grep -Ev '^rtw-wiener|est/wiener/|est/oracle/|est/dint_sensor/|/smooth/|/smooth_oo/|--objective profile|--output-only|est/fwd_|<\(rtw-filter|--sd-model|^rtw-calibrate' | sort -u > make.cmds
grep '^rtw-' smk.txt | grep -v '^rtw-info\|^rtw-map' | sort -u > smk.cmds
# The map of each segment and date (not in the demo): one per date here, from its CNN estimates.
[ "$(grep -c '^rtw-map ' smk.txt)" = "$(($(wc -l < "$WORK/out/synth/manifest.csv") - 1))" ] \
  || die "not one rtw-map per segment and date: $(grep '^rtw-map' smk.txt | head -3)"
[ "$(wc -l < make.cmds)" -ge 40 ] || die "make -n printed only $(wc -l < make.cmds) step commands"
missing=$(comm -23 make.cmds smk.cmds)
[ -z "$missing" ] || die "data/Makefile runs commands the workflow does not: $(echo "$missing" | head -3)"
# and for the journeys Make estimates, the workflow runs nothing Make does not.
test_j=$(awk -F, 'NR > 1 && $6 == "test" { printf "%s|", $1 }' "$WORK/out/synth/manifest.csv")
extra=$(comm -13 make.cmds smk.cmds | grep -E "est/[a-z_]+/(${test_j%|})\.rtw")
[ -z "$extra" ] || die "the workflow runs commands data/Makefile does not: $(echo "$extra" | head -3)"

# 2. Bad manifests: one line naming the file and what is wrong, no job run.
bad() {
  local pattern=$1
  (cd wf && "${smk[@]/recordings.csv/bad.csv}" -n > ../bad.out 2>&1) && die "bad manifest accepted: $pattern"
  grep -q "rtw workflow: error: .*bad.csv.*$pattern" bad.out || die "no '$pattern' in: $(cat bad.out)"
}
printf 'path,vehicle,axle,date,direction,split\njourney_01.rtw,loco1,1,2026-02-01,forward,test\n' > "$WORK/out/synth/bad.csv"
bad "no column reference"
printf 'path,vehicle,axle,date,direction,reference,split\na/j.rtw,l,1,d,forward,,test\nb/j.rtw,l,1,d,forward,,test\n' > "$WORK/out/synth/bad.csv"
bad "journey 'j' twice"
# A split in another case would silently leave the vehicle without a quarter-car fit.
printf 'path,vehicle,axle,date,direction,reference,split\njourney_01.rtw,loco1,1,d,forward,reference.rtw,Train\n' > "$WORK/out/synth/bad.csv"
bad "split 'Train' is not one of train, val, test"
# Files are checked before any job: a recording that does not exist, a time-domain reference,
# a reference that is not a stream.
printf 'path,vehicle,axle,date,direction,reference,split\nnone.rtw,loco1,1,d,forward,,test\n' > "$WORK/out/synth/bad.csv"
bad ":2: path '.*none.rtw': No such file"
printf 'path,vehicle,axle,date,direction,reference,split\njourney_01.rtw,loco1,1,d,forward,journey_02.rtw,test\n' > "$WORK/out/synth/bad.csv"
bad "reference '.*journey_02.rtw' is in the time domain, not in space"
printf 'path,vehicle,axle,date,direction,reference,split\njourney_01.rtw,loco1,1,d,forward,manifest.csv,test\n' > "$WORK/out/synth/bad.csv"
bad "reference '.*manifest.csv' is not an RTW stream"
# A spreadsheet's UTF-8 byte-order mark is not part of the first column's name.
printf '\xef\xbb\xbfpath,vehicle,axle,date,direction,reference,split\njourney_01.rtw,loco1,1,d,forward,reference.rtw,test\n' > "$WORK/out/synth/bom.csv"
(cd wf && "${smk[@]/recordings.csv/bom.csv}" -n > ../bom.out 2>&1) || die "a manifest with a BOM refused: $(tail -3 bom.out)"

# 3. A run: three recordings, the third without a reference (its estimates start from the
#    pre-processed recording; it has no alignment and no reference score).
{
  echo "path,vehicle,axle,date,direction,reference,split"
  echo "journey_01.rtw,loco1,1,2026-02-01,forward,reference.rtw,test"
  echo "journey_02.rtw,loco1,2,2026-02-02,backward,reference.rtw,train"
  echo "journey_03.rtw,loco1,1,2026-02-03,forward,,test"
} > "$WORK/out/synth/three.csv"
mkdir run
(cd run && snakemake -s "$SRC/workflow/Snakefile" --config manifest="$WORK/out/synth/three.csv" bin="$RTW_BIN" \
   "methods=[dint,cnn]" --profile "$SRC/workflow/profiles/local" > ../run.log 2>&1) || die "run failed: $(tail -20 run.log)"
[ -f run/est/cnn/journey_03.rtw ] && [ ! -e run/aligned/journey_03.rtw ] && [ ! -e run/cmp/cnn/journey_03.ref.json ] \
  || die "the journey without a reference: $(cd run && find est aligned cmp -name 'journey_03*')"
[ "$(head -c 4 run/view/archive.png | od -An -tx1 | tr -d ' ')" = 89504e47 ] || die "no PNG figure"
(cd run && /usr/bin/python3 - <<'PY') || die "view: $(cat run/view/archive.csv)"
import csv, json, math
rows = list(csv.DictReader(open("view/archive.csv")))
journeys = {r["journey"]: r for r in rows if r["row"] == "journey"}
segments = [r for r in rows if r["row"] == "segment"]
assert list(journeys) == ["journey_01", "journey_02", "journey_03"], journeys.keys()
assert [r["figure_x"] for r in journeys.values()] == ["1", "2", "3"]
assert len(segments) == 1 and segments[0]["segment"] == "reference" and segments[0]["journey"] == "2", segments
def close(a, b): return abs(float(a) - b) <= 1e-5 * abs(b)
for j in ("journey_01", "journey_02"):
    report = json.load(open(f"aligned/{j}.json"))
    assert close(journeys[j]["align_confidence"], report["confidence"]), j
    assert close(journeys[j]["align_shift_m"], report["shift_m"]), j
    for m in ("dint", "cnn"):
        s = json.load(open(f"cmp/{m}/{j}.ref.json"))[0]
        assert close(journeys[j][f"{m}_ref_rmse_mm"], 1e3 * s["rmse"]), (j, m)
# One map per segment and date: journeys 01 and 02 pass the segment on two dates.
import rtwstream
for j, d in (("journey_01", "2026-02-01"), ("journey_02", "2026-02-02")):
    h, m = rtwstream.read(f"map/reference/{d}.rtw")
    assert rtwstream.names(h) == ["profile", "profile_sd", "profile_valid", "passes"], rtwstream.names(h)
    assert m[:, 3].max() == 1, d
    p = json.load(open(f"map/reference/{d}.json"))["passes"]
    assert [q["source"] for q in p] == [f"est/cnn/{j}.rtw"] and p[0]["status"] == "reference", p
r3 = journeys["journey_03"]
assert r3["align_confidence"] == "" and r3["dint_ref_rmse_mm"] == "" and r3["segment"] == "", r3
assert float(r3["cnn_rms_mm"]) > 0 and float(r3["cnn_trust_physics_rms"]) > 0, r3
# A segment pools its journeys' samples: sqrt(sum n_i e_i^2 / sum n_i).
for m in ("dint", "cnn"):
    s = [json.load(open(f"cmp/{m}/journey_0{i}.ref.json"))[0] for i in (1, 2)]
    pooled = math.sqrt(sum(x["count"] * x["rmse"] ** 2 for x in s) / sum(x["count"] for x in s))
    assert close(segments[0][f"{m}_ref_rmse_mm"], 1e3 * pooled), m
assert float(segments[0]["align_confidence"]) == min(float(journeys[j]["align_confidence"]) for j in ("journey_01", "journey_02"))
PY
# Nothing to do on a rerun; a newer recording remakes its own journey's chain and the view only.
# (Resuming a killed run: tests/programs/workflow_slurm.sh.)
rerun() {
  (cd run && snakemake -s "$SRC/workflow/Snakefile" --config manifest="$WORK/out/synth/three.csv" bin="$RTW_BIN" \
     "methods=[dint,cnn]" -n > ../again.txt 2>&1) || die "dry rerun failed: $(tail -3 again.txt)"
}
rerun
grep -q "Nothing to be done" again.txt || die "a finished run is not up to date: $(cat again.txt)"
touch "$WORK/out/synth/journey_03.rtw"
rerun
jobs=$(awk '$1 == "total" { print $2; exit }' again.txt)
# Its chain, the view and the target, but no score: scores keep to the aligned span,
# and this recording has no reference (two jobs fewer than before: its truth and decoder scores).
[ "$jobs" = 8 ] || die "a newer recording without a reference reruns $jobs jobs, not 8: $(cat again.txt)"
[ "$(grep -o 'j=journey_0[0-9]' again.txt | sort -u)" = "j=journey_03" ] || die "other journeys rerun: $(cat again.txt)"
echo "workflow: ok"
