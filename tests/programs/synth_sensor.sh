# rtw-synth --sensor: the ideal sensor reproduces the data sets made before the IEPE sensor bit for
# bit (every sample and CSV against tests/data/synth_ideal_sensor.sha256, recorded from the code
# before it by tools/dev/make_golden_synth_ideal.sh); the IEPE default changes only the ABA and
# says so in the headers; a bad model is refused.
source "$(dirname "$0")/lib.sh"

small="--length 10 --journeys 3 --rate 2000 --seed 5"
golden="$RTW_SOURCE/tests/data/synth_ideal_sensor.sha256"

fails 2 "--sensor must be iepe or ideal" rtw-synth --out bad $small --sensor pcb
no_file bad

# The ideal sensor: the old samples and CSVs exactly. parameters.csv keeps its old rows first.
check rtw-synth --out old $small --sensor ideal
rows=$(sed -n 's/^# parameters.csv rows: //p' "$golden")
[ -n "$rows" ] || die "no row count in $golden"
grep -v '^#' "$golden" | while read -r sum file; do
  case "$file" in
    *.rtw) got=$(rtw-convert --to raw --format f64 <"old/$file" | sha256sum | cut -c1-64) ;;
    truth/parameters.csv) got=$(head -n "$rows" "old/$file" | sha256sum | cut -c1-64) ;;
    *) got=$(sha256sum <"old/$file" | cut -c1-64) ;;
  esac
  [ "$got" = "$sum" ] || die "--sensor ideal changed $file"
done
rtw-info old/journey_01.rtw | grep -q "history: rtw-synth .* --sensor ideal$" || die "ideal history"
rtw-info old/journey_01.rtw | grep -q "synth_sensor: ideal " || die "ideal sensor key"

# The default, IEPE: recorded in the headers and parameters; the same positions, speeds, truth
# and georeferencing, other ABA.
check rtw-synth --out new $small
info=$(rtw-info new/journey_01.rtw)
echo "$info" | grep -q "synth_sensor: iepe sensitivity=0.01V/g range=500g highpass=0.31831Hz,0.1Hz" ||
  die "iepe sensor key: $info"
echo "$info" | grep -q "history: rtw-synth .* --sensor iepe$" || die "iepe history"
rtw-info new/truth/profile.rtw | grep -q "synth_sensor: iepe" || die "truth header lacks the sensor"
grep -q '^sensor_model,iepe,-$' new/truth/parameters.csv || die "sensor_model row"
grep -q '^sensor_flicker_corner,5.5,Hz$' new/truth/parameters.csv || die "flicker corner row"
grep -q '^daq_coupling,0.1,Hz$' new/truth/parameters.csv || die "coupling row"
same old/truth/journeys.csv new/truth/journeys.csv
same old/manifest.csv new/manifest.csv
for ch in position speed; do
  rtw-compare old/journey_02.rtw new/journey_02.rtw --channel $ch --json >cmp.json
  grep -q '"max_abs_error": 0,' cmp.json || die "the sensor changed $ch: $(cat cmp.json)"
done
rtw-compare old/journey_02.rtw new/journey_02.rtw --channel aba_right --json >cmp.json
grep -q '"max_abs_error": 0,' cmp.json && die "iepe gave the ideal sensor's ABA"

# sensor.txt (rtw-sensor(5)): the corners the data set simulates, as parameters.csv records them;
# none for the ideal sensor.
grep -q '^highpass:' old/sensor.txt && die "the ideal sensor has a high-pass: $(cat old/sensor.txt)"
grep -q '^gain: 1$' old/sensor.txt || die "ideal sensor.txt gain"
want="highpass: $(sed -n 's/^sensor_highpass,\([^,]*\),Hz$/\1/p' new/truth/parameters.csv) \
$(sed -n 's/^daq_coupling,\([^,]*\),Hz$/\1/p' new/truth/parameters.csv)"
grep -qx "$want" new/sensor.txt || die "sensor.txt is not '$want': $(cat new/sensor.txt)"
grep -qx 'highpass: 0.3183098861837907 0.1' new/sensor.txt || die "sensor.txt: $(cat new/sensor.txt)"
check rtw-synth --out clean $small --ideal
grep -q '^highpass:' clean/sensor.txt && die "--ideal records a high-pass"

# (Determinism of the default, now the IEPE sensor, with the seed and any thread count: synth.sh.)
true
