# rtw-train and rtw-cnn: a tiny model trained end to end, determinism, the stream channels
# written, and every refusal it must make (rates, channels, too little data, non-finite samples,
# damaged / truncated / foreign model files, bad options).
source "$RTW_SOURCE/tests/programs/lib.sh"

# sim SECONDS RATE SEED: CSV of aba_right,profile_right with profile = 6 sines of 30-200 Hz and
# aba = its exact second derivative.
sim() {
  awk -v n="$(awk -v s="$1" -v r="$2" 'BEGIN { printf "%d", s * r }')" -v rate="$2" -v seed="$3" 'BEGIN {
    srand(seed); pi = atan2(0, -1)
    for (k = 0; k < 6; k++) { f[k] = 30 + 170 * rand(); p[k] = 2 * pi * rand(); A[k] = 1e-3 / f[k] }
    print "aba_right,profile_right"
    for (t = 0; t < n; t++) {
      u = 0; a = 0
      for (k = 0; k < 6; k++) { w = 2 * pi * f[k]; x = w * t / rate + p[k]; u += A[k] * sin(x); a -= A[k] * w * w * sin(x) }
      printf "%.17g,%.17g\n", a, u
    }
  }'
}
stream_of() { rtw-convert --from csv --rate "$2" --units 'm/s^2 m' -o "$1"; }

sim 1.5 2667 1 | stream_of train.rtw 2667
sim 0.5 2667 2 | stream_of val.rtw 2667
sim 0.5 2000 3 | stream_of rate2000.rtw 2000
sim 0.05 2667 4 | stream_of short.rtw 2667
printf 'aba_right,profile_right\n1,2\nnan,3\n' >nan.csv
for i in $(seq 300); do echo "$i,$((i % 7))"; done >>nan.csv
stream_of nan.rtw 2667 <nan.csv
rtw-convert --from csv --rate 2667 --domain space -o space.rtw < <(sim 0.5 2667 5)
rtw-convert --from csv --rate 2667 --rename aba_right=aba -o renamed.rtw < <(sim 0.5 2667 6)

ARCH=(--encoder 4:5:1,4:5:2,1:5:1 --decoder 4:5:1,1:5:1 --window 256 --batch 4 --epochs 3)
check rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" --log log.csv -o m.rtwm
# The default has linear paths (rtwm(5) version 2; the encoder's as long as the data allows:
# 4 s halved to 1 s, 2666 taps); --linear none is the paper's plain networks (version 1).
head -1 m.rtwm | grep -qx RTWM2 || die "model does not start with RTWM2"
grep -aq '^encoder_linear: 2666:1333$' m.rtwm || die "encoder's linear path: $(grep -a linear m.rtwm)"
grep -aq '^decoder_linear: 668:334$' m.rtwm || die "decoder's linear path: $(grep -a linear m.rtwm)"
check rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" --linear none -o plain.rtwm
head -1 plain.rtwm | grep -qx RTWM1 || die "plain model does not start with RTWM1"
grep -aq '^encoder_linear' plain.rtwm && die "plain model has linear paths"
check rtw-cnn --model plain.rtwm --both -i val.rtw -o plain_both.rtw
# Whole journeys: a part of a journey (frames 1000-2999 of a 4000-frame one, start 1000/2667 s)
# trains with its journey and is refused against another journey or where it does not fit.
sim 1.5 2667 1 | rtw-convert --from csv --rate 2667 --units 'm/s^2 m' --format f32 -o j.rtw
rtw-convert --to csv -i j.rtw | awk 'NR == 1 || (NR >= 1002 && NR <= 3001)' |
  rtw-convert --from csv --rate 2667 --units 'm/s^2 m' --format f32 --start 0.37495313085864267 -o part.rtw
check rtw-train --train part.rtw --train-journeys j.rtw --val val.rtw "${ARCH[@]}" --epochs 1 -o pj.rtwm
sim 1.5 2667 9 | stream_of other.rtw 2667
fails 1 "part.rtw: its aba_right differs from the journey other.rtw at frame 0" \
  rtw-train --train part.rtw --train-journeys other.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "train.rtw: is not a part of the journey part.rtw" \
  rtw-train --train train.rtw --train-journeys part.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 2 "--train-journeys needs one journey per --train file" \
  rtw-train --train train.rtw --train-journeys j.rtw j.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 2 "--linear must be wiener or none" rtw-train --train train.rtw --val val.rtw --linear fir -o x.rtwm
# --physics: the term and its quarter car (rtw-train(1)); the model records both (rtwm(5)).
fails 2 "--physics: 'd2' is not a physics term" rtw-train --train train.rtw --val val.rtw --physics d2 -o x.rtwm
fails 2 "--physics qcar needs the quarter car: give --params FILE" \
  rtw-train --train train.rtw --val val.rtw --physics qcar -o x.rtwm
fails 2 "--params goes with --physics qcar" \
  rtw-train --train train.rtw --val val.rtw --params q.params -o x.rtwm
fails 2 "--no-physics and --physics qcar contradict" \
  rtw-train --train train.rtw --val val.rtw --physics qcar --params q.params --no-physics -o x.rtwm
rtw-qcar params --example >q.params
sed 's/^k_3: 0 /k_3: 1e9 /' q.params >cubic.params
grep -q '^k_3: 1e9' cubic.params || die "no cubic term in cubic.params"
fails 1 "cubic.params: the physics term needs the LTI quarter car" \
  rtw-train --train train.rtw --val val.rtw --physics qcar --params cubic.params -o x.rtwm
no_file x.rtwm
check rtw-train --train train.rtw --val val.rtw --encoder 4:5:1,1:5:1 --decoder 4:5:1,1:5:1 \
  --window 256 --batch 4 --epochs 2 --physics qcar --params q.params --log qlog.csv -o q.rtwm
grep -aqx 'physics: qcar' q.rtwm || die "physics not recorded: $(grep -a physics q.rtwm)"
grep -aqE '^vehicle: m_s=4000 m_us=750 k_s=[0-9.e+]+ c=[0-9.e+]+ k_us=[0-9.e+]+$' q.rtwm ||
  die "vehicle not recorded: $(grep -a vehicle q.rtwm)"
# rtw-cnn --both: a quarter-car model's aba_physics is that quarter car simulated on its profile.
check rtw-cnn --model q.rtwm --both -i val.rtw -o qboth.rtw
check rtw-qcar simulate --params q.params --method exact --channel profile --name aba_sim -i qboth.rtw -o qsim.rtw
rtw-compare qsim.rtw qsim.rtw --channels aba_physics aba_sim | awk 'NR == 2 { exit !($4 < 1e-9 && $4 >= 0) }' ||
  die "aba_physics is not the quarter car on the profile: $(rtw-compare qsim.rtw qsim.rtw --channels aba_physics aba_sim)"
awk -F, 'NR > 1 && !($5 > 0 && $9 > 0) { exit 1 }' qlog.csv || die "no quarter-car physics term in the log"
check rtw-train --train train.rtw --val val.rtw --encoder 4:5:1,1:5:1 --decoder 4:5:1,1:5:1 \
  --window 256 --batch 4 --epochs 2 --no-physics -o none.rtwm
grep -aqx 'physics: off' none.rtwm || die "--no-physics: $(grep -a physics none.rtwm)"
grep -aq '^encoder: 4:5:1,4:5:2,1:5:1$' m.rtwm || die "encoder architecture not recorded"
grep -aq '^command: rtw-train --train train.rtw' m.rtwm || die "command line not recorded"
grep -aq '^rate: 2667$' m.rtwm || die "rate not recorded"
[ "$(wc -l <log.csv)" = 4 ] || die "log has $(wc -l <log.csv) lines, expected header + 3 epochs"
head -1 log.csv | grep -q '^epoch,train_loss,train_profile,train_decoder,train_physics,val_loss' ||
  die "log header: $(head -1 log.csv)"

# Same seed and threads: the same model bit for bit (the command line is the same on stdout).
rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" --threads 2 >a.rtwm 2>/dev/null || die "train a"
rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" --threads 2 >b.rtwm 2>/dev/null || die "train b"
same a.rtwm b.rtwm
rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" --threads 2 --seed 9 >c.rtwm 2>/dev/null
cmp -s a.rtwm c.rtwm && die "another seed gave the same model"
# Several files after one flag (so globs work) are the repeated form: the same model, except the
# recorded command line and the header checksum over it.
cp train.rtw train2.rtw
rtw-train --train train.rtw --train train2.rtw --val val.rtw "${ARCH[@]}" --threads 2 >r.rtwm 2>/dev/null ||
  die "train repeated"
rtw-train --train train.rtw train2.rtw --val val.rtw "${ARCH[@]}" --threads 2 >g.rtwm 2>/dev/null ||
  die "train several after one flag"
same <(grep -av '^command:\|^checksum:' r.rtwm) <(grep -av '^command:\|^checksum:' g.rtwm)
cmp -s a.rtwm r.rtwm && die "a second training file did not change the model"
# Quiet when stderr is not a terminal.
rtw-train --train train.rtw --val val.rtw "${ARCH[@]}" -o q.rtwm 2>err.txt
[ ! -s err.txt ] || die "progress printed to a non-terminal: $(cat err.txt)"

# rtw-train refusals: data (exit 1), options (exit 2); no model file left behind.
fails 1 "rate 2000 differs from 2667" rtw-train --train train.rtw --train rate2000.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "rate 2000 differs from 2667" rtw-train --train train.rtw --val rate2000.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "renamed.rtw: no channel 'aba_right'" rtw-train --train train.rtw --val renamed.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "no channel 'prof'" rtw-train --train train.rtw --val val.rtw --target prof "${ARCH[@]}" -o x.rtwm
fails 1 "short.rtw: too little data: 133 frames, less than one window of 256" rtw-train --train short.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "nan.rtw: channel aba_right sample 1 is NaN" rtw-train --train nan.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "space.rtw: .*space domain" rtw-train --train space.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 1 "missing.rtw" rtw-train --train missing.rtw --val val.rtw "${ARCH[@]}" -o x.rtwm
fails 2 "at least one --train" rtw-train --val val.rtw -o x.rtwm
fails 2 "at least one --val" rtw-train --train train.rtw -o x.rtwm
fails 2 "--beta must be from 0 to 1" rtw-train --train train.rtw --val val.rtw --beta 1.5 -o x.rtwm
fails 2 "--lambda must be >= 0" rtw-train --train train.rtw --val val.rtw --lambda -1 -o x.rtwm
fails 2 "--lr must be positive" rtw-train --train train.rtw --val val.rtw --lr 0 -o x.rtwm
fails 2 "--window must be at least 16" rtw-train --train train.rtw --val val.rtw --window 4 -o x.rtwm
# --threads is the same in every program: 0 (one per core) to 256.
fails 2 "--threads must be 0 \(one per core\) to 256, not 257" rtw-train --train train.rtw --val val.rtw --threads 257 -o x.rtwm
fails 2 "--threads must be 0 \(one per core\) to 256, not -1" rtw-cnn --model m.rtwm --encode --threads -1 -i val.rtw -o x.rtw
fails 2 "--threads must be 0 \(one per core\) to 256" rtw-filter --lowpass 10 --threads 100000 -i val.rtw -o x.rtw
fails 2 "--encoder: kernel sizes must be odd" rtw-train --train train.rtw --val val.rtw --encoder 4:4:1,1:3:1 -o x.rtwm
fails 2 "--decoder: the last layer must have 1 channel" rtw-train --train train.rtw --val val.rtw --decoder 4:3:1 -o x.rtwm
fails 2 "--activation: unknown activation 'sigmoid'" rtw-train --train train.rtw --val val.rtw --activation sigmoid -o x.rtwm
no_file x.rtwm

# rtw-cnn: the channels each mode writes, the header passed through, the history added.
check rtw-cnn --model m.rtwm --encode -i val.rtw -o enc.rtw
rtw-info enc.rtw | grep -q 'names: aba_right profile_right profile profile_valid$' || die "encode names: $(rtw-info enc.rtw)"
rtw-info enc.rtw | grep -q 'units: m/s^2 m m -$' || die "encode units"
rtw-info enc.rtw | grep -q 'history: rtw-cnn --model m.rtwm --encode' || die "no history"
check rtw-cnn --model m.rtwm --encode --replace -i val.rtw -o rep.rtw
rtw-info rep.rtw | grep -q 'names: profile profile_right profile_valid$' || die "replace names: $(rtw-info rep.rtw)"
check rtw-cnn --model m.rtwm --decode -i val.rtw -o dec.rtw
rtw-info dec.rtw | grep -q 'names: aba_right profile_right aba_decoder aba_decoder_valid$' || die "decode names"
check rtw-cnn --model m.rtwm --both -i val.rtw -o both.rtw
rtw-info both.rtw | grep -q 'names: aba_right profile_right profile aba_decoder aba_physics trust_decoder trust_physics profile_valid$' ||
  die "both names: $(rtw-info both.rtw)"
rtw-info both.rtw | grep -q 'frames 1333,' || die "both: frames $(rtw-info both.rtw)"
# The same input on stdin, with 2 threads: the same output.
rtw-cnn --model m.rtwm --both --no-trust <val.rtw >both1.rtw || die "both"
rtw-cnn --model m.rtwm --both --no-trust --threads 2 <val.rtw >both2.rtw || die "both on stdin"
for c in profile aba_decoder aba_physics trust_decoder trust_physics; do
  rtw-compare both1.rtw both2.rtw --channel $c >cmp.txt || die "compare $c"
  awk 'NR == 2 && $6 <= 1e-6 * $8 { ok = 1 } END { exit !ok }' cmp.txt || die "threads changed $c: $(cat cmp.txt)"
done
# --no-trust: the channels and values as before the trust companions (val.rtw is shorter than
# the model's extent: every sample is invalid, so values are compared as text, not by
# rtw-compare, which scores valid samples only).
csv_cols() { rtw-convert --to csv -i "$1" | cut -d, -f"$2"; }
for mode in encode decode both; do
  check rtw-cnn --model m.rtwm --$mode --no-trust -i val.rtw -o nt_$mode.rtw
done
rtw-info nt_encode.rtw | grep -q 'names: aba_right profile_right profile$' || die "--no-trust encode names"
rtw-info nt_decode.rtw | grep -q 'names: aba_right profile_right aba_decoder$' || die "--no-trust decode names"
rtw-info nt_both.rtw | grep -q 'names: aba_right profile_right profile aba_decoder aba_physics trust_decoder trust_physics$' ||
  die "--no-trust both names"
# The input channels pass through as they came; the estimates differ where the trusted run
# faded the record's ends (inside the extent, so all of this short record).
[ "$(csv_cols nt_encode.rtw 1-2)" = "$(csv_cols enc.rtw 1-2)" ] || die "--no-trust changed encode's inputs"
[ "$(csv_cols nt_decode.rtw 1-2)" = "$(csv_cols dec.rtw 1-2)" ] || die "--no-trust changed decode's inputs"
[ "$(csv_cols nt_both.rtw 1-2)" = "$(csv_cols both.rtw 1-2)" ] || die "--no-trust changed both's inputs"
[ "$(csv_cols enc.rtw 4 | tail -n +2 | sort -u)" = 0 ] ||
  die "profile_valid of a record shorter than the extent is not 0"
# --both's aba_decoder is --decode applied to --encode's profile (the decoder's input odd-extended
# at the ends alike; float32 rounding apart).
check rtw-cnn --model m.rtwm --decode --no-trust --channel profile --name aba_decoder \
  -i nt_encode.rtw -o dec_of_enc.rtw
rtw-compare dec_of_enc.rtw nt_both.rtw --channel aba_decoder >cmp.txt || die "compare decoders"
awk 'NR == 2 && $6 <= 1e-5 * $8 { ok = 1 } END { exit !ok }' cmp.txt ||
  die "--both's aba_decoder is not --decode of the profile: $(cat cmp.txt)"
# profile_valid: 0 at the ends, within the model's extent, 1 between for a clean input.
sim 20 2667 9 | stream_of long.rtw 2667
check rtw-cnn --model m.rtwm --encode -i long.rtw -o enc_long.rtw
rtw-convert --to csv -i enc_long.rtw | awk -F, 'NR > 1 { v[NR - 1] = $4 } END {
  n = NR - 1; if (v[1] != 0 || v[n] != 0) exit 1
  for (i = 1; i <= n; i++) ones += v[i] == 1; exit !(ones > 0 && ones < n) }' ||
  die "profile_valid is not 0 at the ends and 1 between"
# profile_sd from an SD model fitted by rtw-calibrate.
check rtw-calibrate --input aba_right --reference profile_right enc_long.rtw:long.rtw -o m.sd
check rtw-cnn --model m.rtwm --encode --sd-model m.sd -i long.rtw -o sd.rtw
rtw-info sd.rtw | grep -q 'names: aba_right profile_right profile profile_valid profile_sd$' ||
  die "--sd-model names: $(rtw-info sd.rtw)"
rtw-convert --to csv -i sd.rtw | awk -F, 'NR > 1 && !($5 > 0) { exit 1 }' || die "profile_sd not positive"
fails 2 "give --sd-model or --no-trust, not both" rtw-cnn --model m.rtwm --encode --sd-model m.sd --no-trust -i val.rtw -o y.rtw
# The encoder of the model, applied to another channel name with --channel.
check rtw-cnn --model m.rtwm --encode --channel aba -i renamed.rtw -o ren_enc.rtw

# rtw-cnn refusals.
head -c 200 m.rtwm >truncated_header.rtwm
head -c $(($(wc -c <m.rtwm) - 3)) m.rtwm >truncated.rtwm
cp m.rtwm damaged.rtwm
printf '\x55' | dd of=damaged.rtwm bs=1 seek=$(($(wc -c <m.rtwm) - 10)) conv=notrunc 2>/dev/null
sed 's/^RTWM2$/RTWM7/' m.rtwm >future.rtwm
fails 1 "rate2000.rtw: rate 2000 differs from the model's training rate 2667" rtw-cnn --model m.rtwm --encode -i rate2000.rtw -o y.rtw
fails 1 "truncated.rtwm: truncated model file" rtw-cnn --model truncated.rtwm --encode -i val.rtw -o y.rtw
fails 1 "truncated_header.rtwm: truncated model file: the header does not end" rtw-cnn --model truncated_header.rtwm --encode -i val.rtw -o y.rtw
fails 1 "damaged.rtwm: damaged model file: .*checksum" rtw-cnn --model damaged.rtwm --encode -i val.rtw -o y.rtw
fails 1 "val.rtw: not an rtw model file" rtw-cnn --model val.rtw --encode -i val.rtw -o y.rtw
fails 1 "future.rtwm: unsupported model file version '7'" rtw-cnn --model future.rtwm --encode -i val.rtw -o y.rtw
fails 1 "nothere.rtwm" rtw-cnn --model nothere.rtwm --encode -i val.rtw -o y.rtw
fails 1 "renamed.rtw: no channel 'aba_right'" rtw-cnn --model m.rtwm --encode -i renamed.rtw -o y.rtw
fails 1 "enc.rtw: the stream has a channel 'profile' already" rtw-cnn --model m.rtwm --encode -i enc.rtw -o y.rtw
fails 1 "nan.rtw: channel aba_right sample 1 is NaN" rtw-cnn --model m.rtwm --encode -i nan.rtw -o y.rtw
fails 1 "space.rtw: .*space domain" rtw-cnn --model m.rtwm --encode -i space.rtw -o y.rtw
fails 2 "give --model" rtw-cnn --encode -i val.rtw -o y.rtw
fails 2 "give one of --encode, --decode or --both" rtw-cnn --model m.rtwm -i val.rtw -o y.rtw
fails 2 "give one of --encode, --decode or --both" rtw-cnn --model m.rtwm --encode --decode -i val.rtw -o y.rtw
fails 2 "--replace and --name go with --encode or --decode" rtw-cnn --model m.rtwm --both --replace -i val.rtw -o y.rtw
fails 2 "--trust-window must lie in \(0, 86400\] s, not 0" rtw-cnn --model m.rtwm --both --trust-window 0 -i val.rtw -o y.rtw
no_file y.rtw
exit 0
