# The per-journey steps of rtw, one command each: the one list that data/Makefile (one machine)
# and workflow/Snakefile (one machine or a Slurm cluster) both run, so that the two cannot drift.
#
# Each STEP_name is a recipe. It may use only what both engines understand:
#   $<  the first input, $(word N,$^) the N-th input, $@ the output,
#   $(@:.rtw=.json) the output with its suffix replaced (a second output of the step),
#   $(NAME) a variable of this file or one the caller sets per step (TRUST).
# Anything else (a Make function, a shell variable written $$X) is refused by the Snakefile
# when it loads; tests/programs/workflow.sh checks that both engines print the same commands.
# The inputs are listed in this order by both callers (the comment above each step).

BAND ?= 1 1000
RATE ?= 2667
# rtw-align: the ABA lags the rail under the axle by the vehicle-track response, a phase delay
# that depends on frequency (Hz:s; the sprung mass near 2.5 Hz, the wheel on the track near
# 22 Hz; below 2 Hz the IEPE sensor's high-passes make it a lead, 64 ms at 1 Hz), measured on the
# training and validation journeys against their truth (a calibration of rtw-synth's vehicle and
# sensor: `make -C data calibration` prints it); the lines of the 0.6 m sleepers
# are notched out of the correlation.
ALIGN ?= --phase-delay 1:-0.06400,1.5:-0.03242,2:-0.01117,2.5:-0.00072,3:0.00006,3.5:-0.00167,4:-0.00204,5:-0.00044,6:-0.00140,7:0.00014,8:0.00064,10:0.00124,12:0.00309,14:0.00273,16:0.00509,18:0.00970,20:0.01467,22:0.01706,25:0.01642,30:0.01415,35:0.01205,40:0.01024,50:0.00735,60:0.00430,70:0.00234 --sleepers 0.6

# Pre-processing. Inputs: the recording. Band-pass 1-1000 Hz (2nd-order Butterworth, zero-phase),
# resample to 2667 Hz.
STEP_pre = rtw-filter --bandpass $(BAND) --channel aba_left --channel aba_right -i $< | rtw-resample --rate $(RATE) -o $@
# Alignment of the trolley reference (paper, section 3.2, and the drift along the journey).
# Inputs: pre-processed, reference. Second output: the report (shift, drift curve, confidence).
STEP_align = rtw-align --reference $(word 2,$^) --bandpass $(BAND) $(ALIGN) --report $(@:.rtw=.json) -i $< -o $@
# The truth through the same chain, for scoring (synthetic data only). Inputs: the true
# position of the journey, the true profile.
STEP_truth = rtw-resample --to-time --position position --reference $< -i $(word 2,$^) | rtw-filter --bandpass $(BAND) | rtw-resample --rate $(RATE) -o $@
# The quarter car fitted on the right rail of one aligned journey (m_us held). Inputs: aligned.
# QCAR_SENSOR: `--sensor FILE` (rtw-sensor(5)) puts the accelerometer chain into the quarter
# car's fit and inverse; data/Makefile gives the data set's sensor.txt, the workflow its config's
# `sensor`; empty: none.
QCAR_SENSOR ?=
STEP_qcar_fit = rtw-qcar fit -i $< -u profile_right -a aba_right $(QCAR_SENSOR) --quiet -o $@
# The smoother's vehicle and prior level (a_v), fitted on the same pair by the smoother's own
# profile error (the noise is the sensor's, the rest of the prior the start file's). Inputs:
# aligned, the sensor file, the starting prior. Second output: the fitted prior.
STEP_smooth_fit = rtw-qcar fit --objective profile -i $< -u profile_right -a aba_right --sensor $(word 2,$^) --prior $(word 3,$^) --prior-out $(@:.params=_fitted.prior) --quiet -o $@
# The same smoother's vehicle and prior from the ABA and speed alone (no reference): the
# Whittle likelihood over 2-60 Hz, below the wheel-on-track resonance the quarter car lacks, the
# support's lines fitted, the noise density the sensor's (an IEPE acquisition's default), the SD
# calibrated by the method of moments. 60 Hz and the journeys (all, not the first alone) were
# chosen on the validation journeys (docs/qcar.md). Inputs: the sensor file, then the
# pre-processed journeys. Second output: the fitted prior.
STEP_smooth_oo_fit = rtw-qcar fit --output-only --sensor $< -i $(word 2,$^) $(if $(word 3,$^),--journeys $(wordlist 3,$(words $^),$^)) --aba aba_right --lowpass 1000 --f-hi 60 --fit-support --datasheet-noise --calibrate-sd --prior-out $(@:.params=_fitted.prior) --quiet -o $@

# Estimates of the left rail on the whole pre-processed journey. One band end to end:
# double integration (exact over the band), the quarter-car inverse (drift high-pass far below
# the band), the Wiener filter and the CNNs (trained on the band-passed reference, their
# encoders' linear paths initialised from the Wiener filter) add no band of their
# own. Inputs: pre-processed.
STEP_dint = rtw-integrate --times 2 --channel aba_left --name profile -i $< -o $@
# The same with the accelerometer chain's high-passes divided out first (rtw-sensor(5): the data
# set's sensor.txt, or a user's datasheet corners). The band-pass before it is zero-phase, so the
# order of the two does not matter. Inputs: pre-processed, the sensor file.
STEP_dint_sensor = rtw-integrate --times 2 --sensor $(word 2,$^) --channel aba_left --name profile -i $< -o $@
# Inputs: pre-processed, quarter-car parameters.
STEP_qcar = rtw-qcar invert --params $(word 2,$^) $(QCAR_SENSOR) --method exact --channel aba_left -i $< -o $@
# The model-based twin: the Kalman/RTS smoother on the quarter car with the accelerometer
# chain and a speed-following prior; its own posterior SD. Inputs: pre-processed, the smoother's
# parameters (STEP_smooth_fit), the sensor file, the prior file (rtw-prior(5)).
STEP_smooth = rtw-qcar smooth --params $(word 2,$^) --sensor $(word 3,$^) --prior $(word 4,$^) --channel aba_left -i $< -o $@
# Inputs: pre-processed, Wiener response (rtw-wiener(5)).
STEP_wiener = rtw-wiener apply --response $(word 2,$^) --channel aba_left --name profile -i $< -o $@
# Inputs: aligned, model (default.rtwm for cnn, nophys.rtwm for cnn_nophys).
STEP_cnn = rtw-cnn --model $(word 2,$^) --both --channel aba_left -i $< -o $@
STEP_cnn_nophys = $(STEP_cnn)
# The same on the right rail (the training journey's figure). Inputs: aligned, model.
STEP_cnn_right = rtw-cnn --model $(word 2,$^) --both --channel aba_right -i $< -o $@

# Scores. Every method appends its estimate as the channel 'profile'.
# Profile RMSE against the aligned reference, on the aligned span only. Inputs: estimate,
# aligned.
STEP_score = rtw-compare $< $(word 2,$^) --channels profile profile_left --within $(word 2,$^) --json > $@
# The same against the truth, on the aligned span only. Inputs: estimate, truth, aligned.
STEP_score_truth = rtw-compare $< $(word 2,$^) --channels profile profile_left --within $(word 3,$^) --json > $@
# The CNN's reconstructed ABA (TRUST = decoder or physics) against the measured ABA.
# Inputs: estimate, aligned.
STEP_score_aba = rtw-compare $< $< --channels aba_$(TRUST) aba_left --within $(word 2,$^) --json > $@
# Count, min, max, mean and RMS of every channel of an estimate: the estimate's RMS and, for
# the CNNs, the trust channels' (trust_decoder, trust_physics). Inputs: estimate.
STEP_info = rtw-info --json $< > $@
