# rtw-synth against rtw-qcar: with flexibility, nonlinearity and noise switched off (--ideal),
# the journeys' ABA is what rtw-qcar's exact quarter car computes from the true profile along
# the true positions, and rtw-qcar invert recovers that profile from the ABA.
source "$(dirname "$0")/lib.sh"
check rtw-synth --out ideal --ideal --length 20 --journeys 2 --seed 2
# The parameters rtw-synth used, as a rtw-qcar params file (k_lin: the linear contact).
awk -F, '$1=="m_s"{print "m_s: "$2} $1=="m_w"{print "m_us: "$2} $1=="k_p"{print "k_s: "$2}
         $1=="c_p"{print "c: "$2} $1=="k_lin"{print "k_us: "$2}' ideal/truth/parameters.csv > p.txt
[ "$(wc -l < p.txt)" = 5 ] || die "parameters: $(cat p.txt)"
rtw-resample --to-time --position position --reference ideal/truth/journey_01.rtw \
  -i ideal/truth/profile.rtw > u.rtw || die "profile at the true positions"
rtw-qcar simulate --params p.txt --method exact --channel profile_left -i u.rtw > a.rtw || die "simulate"
rtw-compare a.rtw ideal/journey_01.rtw --channels aba aba_left --json > sim.json || die "compare"
rtw-qcar invert --params p.txt --method exact --channel aba_left -i ideal/journey_01.rtw \
  | rtw-filter --bandpass 2 1000 > inv.rtw || die "invert"
rtw-filter --bandpass 2 1000 --channel profile_left -i u.rtw > u_band.rtw || die "band"
rtw-compare inv.rtw u_band.rtw --channels profile profile_left --json > inv.json || die "compare"
/usr/bin/python3 - <<'PY' || die "sim: $(cat sim.json) inv: $(cat inv.json)"
import json
s = json.load(open("sim.json"))[0]
assert s["rmse"] < 0.01 * s["rms_b"] and s["correlation"] > 0.9999, s   # within 1 % RMS
i = json.load(open("inv.json"))[0]
assert i["rmse"] < 0.1 * i["rms_b"] and i["correlation"] > 0.99, i
PY
echo "synth vs qcar: ok"
