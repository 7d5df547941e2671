# rtw-plot: a PNG of the requested size, panels stacked, clear errors for bad series.
source "$(dirname "$0")/lib.sh"
/usr/bin/python3 -c '
import math
print("profile,aba")
for i in range(5000):
    print(f"{1e-3 * math.sin(i / 50)!r},{math.cos(i / 7)!r}")
' | rtw-convert --from csv --rate 500 --domain space --units 'm m/s^2' > s.rtw
printf 'a\n1\n2\n' | rtw-convert --from csv --rate 10 > t.rtw
check rtw-plot -o fig.png --title 'Test' s.rtw:profile:predicted s.rtw:profile:true --panel s.rtw:aba
[ "$(head -c 8 fig.png | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ] || die "not a PNG"
# IHDR: width and height, big-endian, at bytes 16..23: 1400 x (50 + 2*340 + 30 + 60)
[ "$(od -An -tu1 -j16 -N8 fig.png | tr -s ' ')" = " 0 0 5 120 0 0 3 52" ] || die "size $(od -An -tu1 -j16 -N8 fig.png)"
# Standard input as one file of several series (read once): the same figure.
check sh -c 'rtw-plot -o stdin.png --title Test -:profile:predicted -:profile:true --panel -:aba < s.rtw'
same fig.png stdin.png
fails 1 "stdin: no channel 'nope'" sh -c 'rtw-plot -o x.png -:nope < s.rtw'
fails 2 "is not FILE:CHANNEL" rtw-plot -o x.png s.rtw
no_file x.png
fails 1 "s.rtw: no channel 'nope'" rtw-plot -o x.png s.rtw:nope
no_file x.png
fails 1 "another domain" rtw-plot -o x.png s.rtw:aba --panel t.rtw:a
fails 1 "missing.rtw: cannot open" rtw-plot -o x.png missing.rtw:a
fails 2 "-o FIG.png is required" rtw-plot s.rtw:aba
fails 2 "needs A < B" rtw-plot -o x.png --range 5 1 s.rtw:aba
no_file x.png
# The trust companions: profile_valid 0 over 4..5 s and NaN at one sample (not valid), profile_sd
# NaN at one sample (unknown: no band there); the same data without them in plain.rtw.
/usr/bin/python3 -c '
import math
print("profile,profile_valid,profile_sd,profile_left")
for i in range(5000):
    t = i / 500
    valid = "nan" if i == 3000 else (0 if 4 <= t < 5 else 1)
    sd = "nan" if i == 4200 else repr(2e-5 * (1 + (i % 97) / 97))
    print(f"{1e-4 * math.sin(i / 80) + 3e-6 * math.sin(i * 1.3)!r},{valid},{sd},{1e-4 * math.sin(i / 80)!r}")
' > trust.csv
rtw-convert --from csv --rate 500 --units 'm - m m' < trust.csv > trust.rtw
cut -d, -f1,4 trust.csv | rtw-convert --from csv --rate 500 --units 'm m' > plain.rtw
check rtw-plot -o all.png --title 'Trust' --panel-title 'Profile: predicted and true' \
  trust.rtw:profile:predicted trust.rtw:profile_left:true \
  --panel --panel-title 'True alone' trust.rtw:profile_left:true --zoom 4.5:1
# 1400 x (50 + 26 + 3*340 + 2*(30 + 26) + 40 + 60): titles above the panels, the zoom's axis.
[ "$(od -An -tu1 -j16 -N8 all.png | tr -s ' ')" = " 0 0 5 120 0 0 5 28" ] || die "size $(od -An -tu1 -j16 -N8 all.png)"
# Without the shading and the band the figure is that of the data without companions.
check rtw-plot -o off.png trust.rtw:profile:predicted trust.rtw:profile_left:true --no-shade --no-band
check rtw-plot -o plain.png plain.rtw:profile:predicted plain.rtw:profile_left:true
same off.png plain.png
check rtw-plot -o on.png trust.rtw:profile:predicted trust.rtw:profile_left:true
cmp -s on.png plain.png && die "the shading and the band changed nothing"
# From standard input (reduced on the grid) the companions are drawn as well.
check sh -c 'rtw-plot -o on_stdin.png -:profile:predicted -:profile_left:true < trust.rtw'
cmp -s on_stdin.png plain.png && die "from standard input the shading and the band are missing"
# NaN only where the convention allows it: in the plotted channel it is refused.
printf 'profile,profile_valid,profile_sd,profile_left\nnan,1,1e-5,0\n0,1,1e-5,0\n' > nan.csv
rtw-convert --from csv --rate 500 --units 'm - m m' < nan.csv > nan.rtw
fails 1 "nan.rtw: channel profile sample 0 is NaN" rtw-plot -o x.png nan.rtw:profile
fails 2 "is not START:LENGTH" rtw-plot -o x.png --zoom 4.5 trust.rtw:profile
fails 2 "LENGTH > 0" rtw-plot -o x.png --zoom 4.5:0 trust.rtw:profile
fails 2 "not --xy" rtw-plot -o x.png --xy --zoom 1:1 a.csv:x:y
fails 2 "two --panel-title for one panel" rtw-plot -o x.png --panel-title A --panel-title B trust.rtw:profile
fails 2 "a panel with no series" rtw-plot -o x.png trust.rtw:profile --panel --panel-title A
no_file x.png
echo "plot: ok"
