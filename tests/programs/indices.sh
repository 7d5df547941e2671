# rtw-indices: a sine's RMS, peak, versine and peak-to-valley per section against their exact
# values; a time-domain journey's carried band from its speed; bad input.
source "$(dirname "$0")/lib.sh"
# 100 m of 1 mm at 1.7 m (the middle of 1-3 m) every 5 mm, in the space domain.
/usr/bin/python3 -c '
import math
print("profile")
for i in range(20000):
    print(repr(1e-3 * math.sin(2 * math.pi * i * 0.005 / 1.7)))
' | rtw-convert --from csv --rate 200 --domain space --units m > sine.rtw
check rtw-indices --section 20 --chord 1 -i sine.rtw -o sine.csv
head -1 sine.csv | grep -q '^start_m,end_m,speed_min,speed_max,shortest_m,longest_m,rms_0.3-1m_mm,' \
  || die "header: $(head -1 sine.csv)"
[ "$(wc -l < sine.csv)" = 6 ] || die "not 5 sections: $(cat sine.csv)"
/usr/bin/python3 - sine.csv <<'PY' || die "sine: $(cat sine.csv)"
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for r in rows[1:-1]:  # away from the band-pass's ends
    assert abs(float(r["rms_1-3m_mm"]) / (1 / math.sqrt(2)) - 1) < 0.01, r
    assert abs(float(r["peak_1-3m_mm"]) - 1) < 0.01, r
    # 1 - cos(pi 1 / 1.7): 0.7248 mm
    assert abs(float(r["versine_1m_mm"]) / (1 - math.cos(math.pi / 1.7)) - 1) < 1e-3, r
    assert abs(float(r["isolated_peak_mm"]) - 1) < 1e-6, r
    assert r["speed_min"] == "" and r["shortest_m"] == "0.01" and r["longest_m"] == "20", r
    assert r["rms_25-70m_mm"] == "" and r["ptv_10-30mm_mm"] == "", r  # longer than 20 m; < 2 d
PY
# In the time domain at 5 m/s (1 kHz, 100 m): with the 1 Hz band edge the profile carries 5 m
# at most, so D1 (3-25 m) and the 10 m chord are not written; the 1-3 m band and the 3 m chord
# are. --band-low 0.1 carries 50 m, limited by a 40 m section: D1 is written.
/usr/bin/python3 -c '
import math
print("position,speed,profile")
for i in range(20000):
    x = 5 * i / 1000
    print(f"{x!r},5,{1e-3 * math.sin(2 * math.pi * x / 1.7)!r}")
' | rtw-convert --from csv --rate 1000 --units m,m/s,m > time.rtw
check rtw-indices --section 20 -i time.rtw -o time.csv
/usr/bin/python3 - time.csv <<'PY' || die "time domain: $(cat time.csv)"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, rows  # 0-20 ... 60-80: the grid ends 2 mm short of 100 m
for r in rows:
    assert (r["speed_min"], r["speed_max"], r["longest_m"]) == ("5", "5", "5"), r
    assert r["rms_3-25m_mm"] == "" and r["versine_10m_mm"] == "", r
    assert r["rms_1-3m_mm"] != "" and r["versine_3m_mm"] != "", r
PY
check rtw-indices --section 40 --band-low 0.1 -i time.rtw -o low.csv
awk -F, 'NR > 1 && ($6 != 40 || $11 == "") { n++ } END { exit n > 0 || NR != 3 }' low.csv \
  || die "--band-low 0.1: $(cat low.csv)"
# A validity companion: the sections holding an invalid sample are left out and counted.
/usr/bin/python3 -c '
import math
print("position,speed,profile,profile_valid")
for i in range(20000):
    x = 5 * i / 1000
    print(f"{x!r},5,{1e-3 * math.sin(2 * math.pi * x / 1.7)!r},{0 if x < 25 else 1}")
' | rtw-convert --from csv --rate 1000 --units m,m/s,m,- > valid.rtw
rtw-indices --section 20 -i valid.rtw -o valid.csv 2> valid.err || die "with _valid: $(cat valid.err)"
grep -qx 'rtw-indices: 2 of 4 whole sections left out: they hold samples the channel.s _valid companion marks invalid' valid.err \
  || die "left-out report: $(cat valid.err)"
[ "$(cut -d, -f1 valid.csv | tr '\n' ' ')" = "start_m 40 60 " ] || die "sections kept: $(cat valid.csv)"
# Bad input: one line naming the file, no output file.
fails 2 "the section must be positive" rtw-indices --section 0 -i sine.rtw -o bad.csv
fails 2 "a chord must be positive" rtw-indices --chord -1 -i sine.rtw -o bad.csv
fails 2 "0 <= LOW < HIGH" rtw-indices --band-low 5 --band-high 2 -i sine.rtw -o bad.csv
fails 1 "sine.rtw: .*covers no whole section of 500 m" rtw-indices --section 500 -i sine.rtw -o bad.csv
fails 1 "sine.rtw: .*'nope'" rtw-indices --channel nope -i sine.rtw -o bad.csv
/usr/bin/python3 -c 'print("a"); print(1); print(2)' | rtw-convert --from csv --rate 10 --units m/s > speedonly.rtw
fails 1 "speedonly.rtw: no profile channel" rtw-indices -i speedonly.rtw -o bad.csv
no_file bad.csv
echo "indices: ok"
