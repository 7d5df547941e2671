# rtw-synth --line generates in memory that does not depend on the journey's length: the peak
# resident set of a 2-minute and a 20-minute journey at 20 625 Hz with two axle boxes (--line 0.4
# and 7.5 with seed 1; 2.5 M and 25 M frames) differs by less than 20 %. Whole-signal generation
# would hold at least the 25 M frames of two ABA channels in f64, 400 MB, for the longer one.
source "$(dirname "$0")/lib.sh"

[ -x /usr/bin/time ] || die "/usr/bin/time missing (scripts/install-deps --test installs it)"
peak_kb() { /usr/bin/time -f %M -o peak.txt "$@" >/dev/null || die "'$*' failed"; cat peak.txt; }

for km in 0.4 7.5; do
  peak[${km%.*}]=$(peak_kb rtw-synth --out l$km --line $km --threads 2)
  dur[${km%.*}]=$(sed -n 2p l$km/manifest.csv | cut -d, -f7)
  rm -rf l$km
done
echo "peak KB: ${dur[0]} s journey ${peak[0]}, ${dur[7]} s journey ${peak[7]}"
awk -v a="${dur[0]}" -v b="${dur[7]}" 'BEGIN { exit !(a > 110 && a < 130 && b > 1180 && b < 1260) }' ||
  die "durations ${dur[0]} s and ${dur[7]} s are not about 2 and 20 minutes"
awk -v a="${peak[0]}" -v b="${peak[7]}" 'BEGIN { exit !(b < 1.2 * a) }' ||
  die "peak ${peak[7]} KB for 20 minutes against ${peak[0]} KB for 2 minutes"
