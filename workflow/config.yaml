# Defaults of the rtw workflow; override with --configfile FILE or --config KEY=VALUE.
# manifest: the recordings, CSV with columns path, vehicle, axle, date, direction, reference,
#   split (optional: journey, segment, truth, truth_profile); docs/workflow.md. Required.
manifest: ""
# The methods run on every recording (dint, qcar, cnn_nophys, cnn).
methods: [dint, qcar, cnn_nophys, cnn]
# The method whose estimates rtw-map fuses into one map per segment and date (one of methods;
# empty: cnn; a method not run: no maps).
map_method: ""
# Folder of default.rtwm and nophys.rtwm; empty: the shipped data/models.
models: ""
# Folder of the rtw programs, put first on PATH; empty: PATH as it is.
bin: ""
# The accelerometer chain (rtw-sensor(5)) in the quarter car's fit and inverse; empty: none.
sensor: ""
# Band (Hz) and rate (Hz) of the pre-processing; empty: data/steps.mk's BAND and RATE.
band: ""
rate: ""
