# rtw-roughness: an exact sine lands in its band at its level (0.5 dB); rtw-synth's roughness at
# ISO 3095 + 10 dB comes back within 2 dB per band; the figure; bad input.
source "$(dirname "$0")/lib.sh"
# 60 m of a 10 um sine of 8 cm wavelength every 0.5 mm: 20 log10(10 / sqrt 2) = 16.99 dB.
/usr/bin/python3 -c '
import math
print("profile")
for i in range(120000):
    print(repr(10e-6 * math.sin(2 * math.pi * i / 2000 / 0.08)))
' | rtw-convert --from csv --rate 2000 --domain space --units m > sine.rtw
rtw-roughness < sine.rtw > sine.csv || die "rtw-roughness exited $?"
head -1 sine.csv | grep -qx 'wavelength,limit,s0,s20,s40,all,exceed' || die "header: $(head -1 sine.csv)"
awk -F, '$1 == "0.08" { for (c = 3; c <= 6; c++) if ($c < 16.49 || $c > 17.49) exit 1; found = 1 }
         END { exit !found }' sine.csv || die "sine level: $(grep '^0.08,' sine.csv)"
awk -F, 'NR > 1 && $1 != "0.08" && $1 != "0.1" && $1 != "0.063" && $6 > -10 { exit 1 }' sine.csv || die "leakage: $(cat sine.csv)"
check rtw-roughness --section 30 -i sine.rtw -o s30.csv
head -1 s30.csv | grep -qx 'wavelength,limit,s0,s30,all,exceed' || die "--section 30: $(head -1 s30.csv)"
# rtw-synth --roughness 10: the pure roughness channel of the truth.
check rtw-synth --out syn --length 45 --journeys 1 --roughness 10 --rate 2000
check rtw-roughness --channel roughness_left -i syn/truth/profile.rtw -o syn.csv
awk -F, -v n=0 'NR > 1 { d = $(NF - 1) - ($2 + 10); if (d < -2 || d > 2) exit 1; n++ } END { exit n != 22 }' syn.csv \
  || die "synth roughness not within 2 dB of ISO 3095 + 10: $(cat syn.csv)"
# The spectrum as a figure: wavelength on a logarithmic axis, long waves on the left.
check rtw-plot --xy --log-x --reverse-x --xlabel 'wavelength (m)' --ylabel 'dB re 1 um' -o fig.png \
  syn.csv:wavelength:all:measured syn.csv:wavelength:limit:'ISO 3095'
[ "$(head -c 8 fig.png | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ] || die "not a PNG"
fails 1 "syn.csv: no column 'nope'" rtw-plot --xy -o x.png syn.csv:wavelength:nope
fails 2 "need --xy" rtw-plot --log-x -o x.png sine.rtw:profile
no_file x.png
# A time-domain journey: its profile channel mapped with the position channel.
/usr/bin/python3 -c '
import math
print("profile,position")
for i in range(20000):
    x = 5.0 * i / 2000
    print(f"{10e-6 * math.sin(2 * math.pi * x / 0.08)!r},{x!r}")
' | rtw-convert --from csv --rate 2000 --units 'm m' > time.rtw
check rtw-roughness -i time.rtw -o time.csv
awk -F, '$1 == "0.08" { exit !($3 > 16.49 && $3 < 17.49) }' time.csv || die "time domain: $(cat time.csv)"
# Sampled every 2.5 mm: bands shorter than 5 mm were never measured.
awk -F, '$1 == "0.005" { n += $3 == "nan" } $1 == "0.0063" { n += $3 != "nan" } END { exit n != 2 }' time.csv \
  || die "the 5 mm band should be unresolved, 6.3 mm resolved: $(cat time.csv)"
# Bad input.
fails 1 "sine.rtw: .*covers no whole section of 100 m" rtw-roughness --section 100 -i sine.rtw -o out.csv
no_file out.csv
fails 2 "section must be positive" rtw-roughness --section 0 -i sine.rtw
fails 1 "no profile channel" sh -c "printf 'a\n1\n2\n' | rtw-convert --from csv --rate 1 | rtw-roughness"
fails 1 "time.rtw: no channel 'nope'" rtw-roughness --channel nope -i time.rtw
# A validity companion: the section holding an invalid sample (25 m: s20) is left out of the
# columns and of `all`, and counted on stderr; all valid, the CSV is the one without it.
rtw-convert --to csv -i sine.rtw | awk -F, 'NR == 1 { print $0 ",profile_valid,profile_sd"; next }
  { print $0 "," (NR == 50002 ? 0 : 1) ",1e-6" }' |
  rtw-convert --from csv --rate 2000 --domain space --units 'm - m' > sinev.rtw
rtw-roughness -i sinev.rtw -o v.csv 2> v.err || die "rtw-roughness with a companion exited $?"
head -1 v.csv | grep -qx 'wavelength,limit,s0,s40,all,exceed' || die "left out: $(head -1 v.csv)"
grep -qx 'rtw-roughness: 1 of 3 whole sections left out: .*' v.err || die "report: $(cat v.err)"
[ "$(cut -d, -f3 v.csv)" = "$(cut -d, -f3 sine.csv)" ] || die "s0 changed"
rtw-convert --to csv -i sine.rtw | awk -F, 'NR == 1 { print $0 ",profile_valid"; next } { print $0 ",1" }' |
  rtw-convert --from csv --rate 2000 --domain space --units 'm -' > sine1.rtw
rtw-roughness -i sine1.rtw -o v1.csv 2> v1.err || die "exited $?"
same v1.csv sine.csv
[ ! -s v1.err ] || die "a report without anything left out: $(cat v1.err)"
rtw-convert --to csv -i sine.rtw | awk -F, 'NR == 1 { print $0 ",profile_valid"; next } { print $0 ",0" }' |
  rtw-convert --from csv --rate 2000 --domain space --units 'm -' > sine0.rtw
fails 1 'sine0.rtw: every whole section \(3\) holds a sample profile_valid marks invalid' rtw-roughness -i sine0.rtw
# --fit-transfer and --from-aba: a journey at 5 m/s whose ABA is the profile (a 10 um sine of
# 8 cm and 1 um of white roughness) times 1e6 plus the sensor's noise; the transfer fitted on it
# (no contact filter, no despiking); the 80 mm band at 16.99 dB within 1 dB, in its interval.
/usr/bin/python3 -c '
import math, random
random.seed(5)
print("aba,position,speed,profile")
for i in range(120000):
    x = 5.0 * i / 2000
    z = 10e-6 * math.sin(2 * math.pi * x / 0.08) + 1e-6 * random.gauss(0, 1)
    print(f"{1e6 * z + 0.01 * random.gauss(0, 1)!r},{x!r},5,{z!r}")
' | rtw-convert --from csv --rate 2000 --units 'm/s^2 m m/s m' > aba.rtw
check rtw-roughness --fit-transfer --train aba.rtw --channel aba --reference profile --contact-length 0 \
  --despike 0 --shortest-reference 0 --noise-density 1e-7 -o aba.transfer
grep -q '^contact_length: 0$' aba.transfer || die "transfer file: $(head -5 aba.transfer)"
check rtw-roughness --from-aba --transfer aba.transfer --noise-density 1e-7 -i aba.rtw -o aba.csv
head -1 aba.csv | grep -q '^wavelength,limit,s0,s0_lo,s0_hi,s20,s20_lo,s20_hi,' || die "--from-aba header: $(head -1 aba.csv)"
awk -F, '$1 == "0.08" { for (c = 3; c < NF - 1; c += 3) if ($c < 15.99 || $c > 17.99 || $(c + 1) > $c || $(c + 2) < $c) exit 1; found = 1 }
         END { exit !found }' aba.csv || die "--from-aba sine level: $(grep '^0.08,' aba.csv)"
fails 2 "from-aba needs --transfer" rtw-roughness --from-aba -i aba.rtw
fails 2 "transfer needs --from-aba" rtw-roughness --transfer aba.transfer -i aba.rtw
fails 2 "fit-transfer needs --train" rtw-roughness --fit-transfer -o t.transfer
no_file t.transfer
fails 1 "aba.rtw: the reference 'aba' is not a profile in m" rtw-roughness --fit-transfer --train aba.rtw --channel aba --reference aba -o t.transfer
no_file t.transfer
printf 'band: 1 2 0 3\n' > bad.transfer
fails 1 "bad.transfer: fewer than two bands" rtw-roughness --from-aba --transfer bad.transfer -i aba.rtw -o out.csv
no_file out.csv
fails 1 "sine.rtw: the spectral route needs a time-domain stream" rtw-roughness --from-aba --transfer aba.transfer --channel profile -i sine.rtw
echo "roughness: ok"
