# rtw-synth: bad options, no partial data set, determinism, the layout of the data set.
source "$(dirname "$0")/lib.sh"

small="--length 10 --journeys 3 --rate 2000"

# Bad options: exit 2, nothing written.
fails 2 "length" rtw-synth --out ds $small --length -5
no_file ds
fails 2 "length" rtw-synth --out ds --length 0
fails 2 "journeys" rtw-synth --out ds --journeys 0
fails 2 "track must be low or high" rtw-synth --out ds --track medium
fails 2 "rate" rtw-synth --out ds --rate 0
fails 2 "length must be at most" rtw-synth --out ds --length 1e6
fails 2 "threads" rtw-synth --out ds --threads -1
fails 2 "roughness" rtw-synth --out ds --roughness 100
fails 2 "seed" rtw-synth --out ds --seed -3
fails 2 "format" rtw-synth --out ds --format f16
fails 2 "--out" rtw-synth --length 12
no_file ds
[ -z "$(ls | grep -v -x -e stderr -e stdout)" ] || die "bad options left files: $(ls)"

# An output folder that cannot be written: exit 1, nothing left behind.
touch plain
fails 1 "plain/ds: cannot create the output folder" rtw-synth --out plain/ds $small
fails 1 "exists and is not a folder" rtw-synth --out plain $small
mkdir mine && echo keep >mine/notes.txt
fails 1 "mine: exists and is not an rtw-synth data set" rtw-synth --out mine $small
[ "$(cat mine/notes.txt)" = keep ] || die "a foreign folder was touched"
[ -z "$(ls -d mine.tmp.* 2>/dev/null)" ] || die "temporary folder left behind"

# A data set: files, channels, rates, split.
check rtw-synth --out a $small --seed 5
for f in manifest.csv journey_01.rtw journey_02.rtw journey_03.rtw reference.rtw \
         truth/profile.rtw truth/defects.csv truth/parameters.csv truth/journeys.csv \
         truth/journey_01.rtw; do
  [ -s "a/$f" ] || die "a/$f missing"
done
[ -z "$(ls -d a.tmp.* 2>/dev/null)" ] || die "temporary folder left behind"
head -1 a/manifest.csv | grep -q '^journey,file,direction,speed_class,mean_speed,split' ||
  die "manifest header: $(head -1 a/manifest.csv)"
[ "$(wc -l <a/manifest.csv)" = 4 ] || die "manifest rows"
grep -q '^01,journey_01.rtw,forward,25,' a/manifest.csv || die "journey 1 row: $(cat a/manifest.csv)"
grep -q '^02,journey_02.rtw,backward,25,' a/manifest.csv || die "journey 2 row"
info=$(rtw-info a/journey_01.rtw)
echo "$info" | grep -q "names: aba_left aba_right position speed" || die "journey channels: $info"
echo "$info" | grep -q "units: m/s^2 m/s^2 m m/s" || die "journey units"
echo "$info" | grep -q "rate: 2000" || die "journey rate"
echo "$info" | grep -q "domain: time" || die "journey domain"
echo "$info" | grep -q "synth_seed: 5" || die "seed key"
echo "$info" | grep -q "synth_options: length=10 journeys=3 track=low rate=2000" || die "options key"
echo "$info" | grep -q "synth_version: " || die "version key"
ref=$(rtw-info a/reference.rtw)
echo "$ref" | grep -q "names: profile_left profile_right" || die "reference channels: $ref"
echo "$ref" | grep -q "domain: space" || die "reference domain"
echo "$ref" | grep -q "rate: 500$" || die "reference rate"
echo "$ref" | grep -q "frames 5001," || die "reference covers 0..10 m every 2 mm: $ref"

# Determinism: the same seed and options give the same bytes, wherever written and with any
# number of threads; another seed gives other data.
check rtw-synth --out b $small --seed 5 --threads 1
diff -r a b >/dev/null || die "same seed, different files: $(diff -rq a b)"
check rtw-synth --out c --length 10 --journeys 1 --rate 2000 --seed 6
cmp -s a/journey_01.rtw c/journey_01.rtw && die "another seed gave the same journey"
cmp -s a/truth/profile.rtw c/truth/profile.rtw && die "another seed gave the same profile"

# --ideal: exact georeferencing, recorded in the header, the same track truth.
check rtw-synth --out i --length 10 --journeys 1 --rate 2000 --seed 6 --ideal
rtw-info i/journey_01.rtw | grep -q "synth_options: .* ideal" || die "ideal not in the header"
for ch in profile_left profile_right; do
  rtw-compare i/truth/profile.rtw c/truth/profile.rtw --channel $ch --json >cmp.json
  grep -q '"max_abs_error": 0,' cmp.json || die "--ideal changed the track truth: $(cat cmp.json)"
done
rtw-compare i/journey_01.rtw c/journey_01.rtw --channel aba_left --json >cmp.json
grep -q '"max_abs_error": 0,' cmp.json && die "--ideal gave the same ABA as the full world"
rtw-synth --help | grep -q -- "--ideal" || die "--ideal not in --help"

# Regenerating over an existing data set replaces it completely.
check rtw-synth --out a --length 8 --journeys 1 --rate 2000 --seed 5
[ ! -e a/journey_02.rtw ] || die "old journey left in a replaced data set"
[ "$(wc -l <a/manifest.csv)" = 2 ] || die "replaced manifest"
[ -z "$(ls -d a.old.* a.tmp.* 2>/dev/null)" ] || die "old or temporary folder left behind"
exit 0
