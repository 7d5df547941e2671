# The paper's study on rtw-synth data, in one Make run.
#
#   make -C data -j2 [demo]   the pipeline with the shipped models (no training): summary + figures
#   make -C data -j2 study    the whole study, training both CNNs from scratch
#   make -C data model        retrain the shipped default model (data/models/) from scratch
#   make -C data alignment    rtw-align's residual position error, drift and rigid, every journey,
#                             and the drift figure (results/fig_drift.png)
#   make -C data calibration  the vehicle's phase delay for rtw-align (steps.mk's ALIGN), measured
#                             on the training and validation journeys
#   make -C data -j2 condition  after the demo: the defect list, the roughness spectra and the
#                             section indices, scored
#   make -C data -j2 efficiency  after the demo: every data-driven method trained on less and
#                             less reference data (docs/nn.md), its table and figure
#   make -C data map          after the demo: the test journeys' estimates fused into one track
#                             map by rtw-map for 1, 2, 4 and all passes, scored (docs/map.md)
#
# Every recipe is one line of rtw programs that can be copied into a pipeline of one's own.
# Outputs go below $(OUT); nothing is rebuilt unless an input changed. Variables:
BIN      ?= $(abspath ../build/tools)
OUT      ?= work
SEED     ?= 1
SYNTH    ?=
# The CNNs are trained with rtw-train's defaults (linear paths initialised from the
# Wiener filter, whole journeys, early stopping on the validation journeys), each with its
# physics term named (--physics); TRAIN adds options.
TRAIN    ?= --threads 2
# Empty: rtw-train's default (tests/programs/study.sh scales the study down with it).
EPOCHS   ?=
# The quarter car with the data set's accelerometer chain (rtw-sensor(5), rtw-synth's sensor.txt).
QCAR_SENSOR ?= --sensor $(OUT)/synth/sensor.txt
# The commands of the per-journey steps, shared with workflow/Snakefile (BAND, RATE, ALIGN).
include steps.mk
# Welch segment of the Wiener filter: 4 s (0.25 Hz bins), chosen on the validation journeys (left
# and right rail of 14 and 17; never the test journeys): profile RMSE 0.079-0.122 mm at 2 s,
# 0.078-0.117 mm at 4 s, 0.089-0.228 mm at 8 s. Longer segments resolve bins below 1 Hz whose
# fitted gain (about 1/w^2) does not carry over to other journeys.
WIENER_SEGMENT ?= 4
# The oracle's segment: the Wiener filter's (the same resolution).
ORACLE_SEGMENT ?= 4
export PATH := $(BIN):$(PATH)
# The study's scripts import python/rtwstream.py.
export PYTHONPATH := $(abspath ../python)$(if $(PYTHONPATH),:$(PYTHONPATH))
SHELL    := /bin/bash
.SHELLFLAGS := -o pipefail -c
.DELETE_ON_ERROR:
.SECONDARY:

S      := $(OUT)/synth
MODELS ?= $(OUT)/models
# Estimates, scores and results of one run (demo: shipped models; study: trained ones) live
# apart, so that the two never mix; data, alignment, truth and the quarter car are shared.
RUN    ?= demo
V      := $(OUT)/$(RUN)
# The split, read from the data set's manifest (journey,file,direction,speed_class,...,split).
$(OUT)/split.mk: $(S)/manifest.csv
	awk -F, 'NR > 1 { s[$$6] = s[$$6] " " $$1 } END { print "TRAIN_J :=" s["train"]; print "VAL_J :=" s["val"]; print "TEST_J :=" s["test"] }' $< > $@
-include $(OUT)/split.mk

METHODS := dint dint_sensor qcar smooth smooth_oo cnn_nophys cnn wiener oracle
# The forward direction, profile -> ABA, on the aligned span (the reference profile is the input).
FORWARD := fwd_d2 fwd_qcar fwd_wiener
FIRST_TEST  = $(firstword $(TEST_J))
FIRST_TRAIN = $(firstword $(TRAIN_J))

.PHONY: demo study model data clean
.DEFAULT_GOAL := demo
demo:  ; $(MAKE) RUN=demo MODELS=models summary
study: ; $(MAKE) RUN=study MODELS=$(OUT)/models summary
model: ; rm -f models/default.rtwm models/nophys.rtwm && $(MAKE) MODELS=models FORCE_TRAIN=1 models/default.rtwm models/nophys.rtwm
data: $(S)/manifest.csv

# 1. The data set: journeys, the trolley reference and the truth.
$(S)/manifest.csv:
	@mkdir -p $(OUT)
	rtw-synth --out $(S) --seed $(SEED) $(SYNTH)
# sensor.txt: the accelerometer chain rtw-synth simulated (rtw-sensor(5); a data set made before
# rtw-synth wrote it has none: rtw-integrate --sensor names the missing file).
$(S)/journey_%.rtw $(S)/truth/journey_%.rtw: $(S)/manifest.csv ;
$(S)/sensor.txt: $(S)/manifest.csv ;
$(S)/reference.rtw $(S)/truth/profile.rtw: $(S)/manifest.csv ;

# 2. Per journey: band-pass 1-1000 Hz (2nd-order Butterworth, zero-phase), resample to 2667 Hz,
#    align the trolley reference; the truth taken through the same chain for scoring.
$(OUT)/pre/%.rtw: $(S)/journey_%.rtw
	@mkdir -p $(@D)
	$(STEP_pre)
$(OUT)/aligned/%.rtw: $(OUT)/pre/%.rtw $(S)/reference.rtw
	@mkdir -p $(@D)
	$(STEP_align)
$(OUT)/truth/%.rtw: $(S)/truth/journey_%.rtw $(S)/truth/profile.rtw
	@mkdir -p $(@D)
	$(STEP_truth)

# 3. Models: trained on the right rail of the training journeys, validated on the validation ones.
TRAIN_FILES = $(patsubst %,--train $(OUT)/aligned/%.rtw,$(TRAIN_J))
VAL_FILES   = $(patsubst %,--val $(OUT)/aligned/%.rtw,$(VAL_J))
# The CNNs see the whole pre-processed journeys; the loss is masked to the aligned span.
JOURNEYS    = --train-journeys $(patsubst %,$(OUT)/pre/%.rtw,$(TRAIN_J)) --val-journeys $(patsubst %,$(OUT)/pre/%.rtw,$(VAL_J))
ALIGNED_TV  = $(patsubst %,$(OUT)/aligned/%.rtw,$(TRAIN_J) $(VAL_J))
ifeq ($(MODELS),models)
ifndef FORCE_TRAIN
TRAIN_DEPS := # the shipped models are used as they are
else
TRAIN_DEPS = $(ALIGNED_TV)
endif
else
TRAIN_DEPS = $(ALIGNED_TV)
endif
$(MODELS)/default.rtwm: $(TRAIN_DEPS)
	@mkdir -p $(@D)
	rtw-train $(TRAIN_FILES) $(VAL_FILES) $(JOURNEYS) --input aba_right --target profile_right --physics second-derivative --seed $(SEED) $(if $(EPOCHS),--epochs $(EPOCHS)) $(TRAIN) --log $(OUT)/$(@F).log -o $@
$(MODELS)/nophys.rtwm: $(TRAIN_DEPS)
	@mkdir -p $(@D)
	rtw-train $(TRAIN_FILES) $(VAL_FILES) $(JOURNEYS) --input aba_right --target profile_right --physics none --seed $(SEED) $(if $(EPOCHS),--epochs $(EPOCHS)) $(TRAIN) --log $(OUT)/$(@F).log -o $@
# The quarter car fitted on the right rail of the first training journey (m_us held).
$(OUT)/qcar.params: $(OUT)/aligned/$(FIRST_TRAIN).rtw $(S)/sensor.txt
	$(STEP_qcar_fit)
# The smoother's vehicle and its prior's level, fitted by the smoother's own profile error on the
# same pair; the prior file beside it (smooth_fitted.prior) comes from the same command.
$(OUT)/smooth.params: $(OUT)/aligned/$(FIRST_TRAIN).rtw $(S)/sensor.txt smooth.prior
	$(STEP_smooth_fit)
$(OUT)/smooth_fitted.prior: $(OUT)/smooth.params ;
# The same smoother from the training journeys' right-rail ABA alone (output-only: no reference).
$(OUT)/smooth_oo.params: $(S)/sensor.txt $(patsubst %,$(OUT)/pre/%.rtw,$(TRAIN_J))
	$(STEP_smooth_oo_fit)
$(OUT)/smooth_oo_fitted.prior: $(OUT)/smooth_oo.params ;

# The Wiener filter ABA -> profile from Welch cross-spectra of the training journeys' right rail.
$(OUT)/wiener.response: $(patsubst %,$(OUT)/aligned/%.rtw,$(TRAIN_J))
	rtw-wiener fit $(TRAIN_FILES) --input aba_right --target profile_right --segment $(WIENER_SEGMENT) -o $@
# The information limit (an oracle, not a method): the Wiener filter fitted with hindsight on
# the test journeys' own left rail (ABA against the aligned trolley profile, the same resolution),
# applied to them like (e). The spectral coherence bound of that fit, sqrt(sum S_yy (1 - g2) df),
# is in its header but is no bound here: 4 s segments cut the long impulse response of ABA ->
# profile (about 1/w^2 down to 1 Hz), which biases the coherence low, and the filter (e), fitted
# on other journeys, scores below it. The applied hindsight filter is a score like the others.
$(OUT)/oracle.response: $(patsubst %,$(OUT)/aligned/%.rtw,$(TEST_J))
	rtw-wiener fit $(patsubst %,--train $(OUT)/aligned/%.rtw,$(TEST_J)) --input aba_left --target profile_left --segment $(ORACLE_SEGMENT) -o $@

# The forward direction: the second time derivative of the profile, the Wiener filter profile ->
# ABA (same training data), and the quarter car simulated with its fitted parameters; each
# appends its ABA as 'aba_predicted'.
$(OUT)/wiener_forward.response: $(patsubst %,$(OUT)/aligned/%.rtw,$(TRAIN_J))
	rtw-wiener fit $(TRAIN_FILES) --input profile_right --target aba_right --segment $(WIENER_SEGMENT) -o $@
$(V)/est/fwd_wiener/%.rtw: $(OUT)/aligned/%.rtw $(OUT)/wiener_forward.response
	@mkdir -p $(@D)
	rtw-wiener apply --response $(OUT)/wiener_forward.response --channel profile_left --name aba_predicted -i $< -o $@
# The physics of eq. 9 alone: the ABA as the second time derivative of the profile.
$(V)/est/fwd_d2/%.rtw: $(OUT)/aligned/%.rtw
	@mkdir -p $(@D)
	rtw-integrate --differentiate --times 2 --channel profile_left --name aba_predicted -i $< -o $@
$(V)/est/fwd_qcar/%.rtw: $(OUT)/aligned/%.rtw $(OUT)/qcar.params $(S)/sensor.txt
	@mkdir -p $(@D)
	rtw-qcar simulate --params $(OUT)/qcar.params $(QCAR_SENSOR) --method exact --channel profile_left --name aba_predicted -i $< -o $@
$(V)/cmp/fwd_%.forward.json: $(V)/est/fwd_%.rtw
	@mkdir -p $(@D)
	rtw-compare $< $< --channels aba_predicted aba_left --json > $@

# 4. The methods on the left rail of the test journeys, each on the whole pre-processed journey
#    as a user runs it on a recording (only the scores keep to the aligned span, step 5). One band end to end: the ABA and the
#    reference are band-passed once (steps 2 and rtw-align); double integration (exact over the
#    band), the quarter-car inverse (drift high-pass far below the band), the Wiener filter and
#    the CNNs add no band of their own (the CNNs were trained on the band-passed reference, their
#    encoders start from the Wiener filter, so a band-pass of their outputs would be a second
#    band).
$(V)/est/dint/%.rtw: $(OUT)/pre/%.rtw
	@mkdir -p $(@D)
	$(STEP_dint)
$(V)/est/dint_sensor/%.rtw: $(OUT)/pre/%.rtw $(S)/sensor.txt
	@mkdir -p $(@D)
	$(STEP_dint_sensor)
$(V)/est/qcar/%.rtw: $(OUT)/pre/%.rtw $(OUT)/qcar.params $(S)/sensor.txt
	@mkdir -p $(@D)
	$(STEP_qcar)
$(V)/est/smooth/%.rtw: $(OUT)/pre/%.rtw $(OUT)/smooth.params $(S)/sensor.txt $(OUT)/smooth_fitted.prior
	@mkdir -p $(@D)
	$(STEP_smooth)
$(V)/est/smooth_oo/%.rtw: $(OUT)/pre/%.rtw $(OUT)/smooth_oo.params $(S)/sensor.txt $(OUT)/smooth_oo_fitted.prior
	@mkdir -p $(@D)
	$(STEP_smooth)
$(V)/est/oracle/%.rtw: $(OUT)/pre/%.rtw $(OUT)/oracle.response
	@mkdir -p $(@D)
	$(STEP_wiener)
$(V)/est/wiener/%.rtw: $(OUT)/pre/%.rtw $(OUT)/wiener.response
	@mkdir -p $(@D)
	$(STEP_wiener)
$(V)/est/cnn/%.rtw: $(OUT)/pre/%.rtw $(MODELS)/default.rtwm
	@mkdir -p $(@D)
	$(STEP_cnn)
$(V)/est/cnn_nophys/%.rtw: $(OUT)/pre/%.rtw $(MODELS)/nophys.rtwm
	@mkdir -p $(@D)
	$(STEP_cnn_nophys)
$(V)/est/train/%.rtw: $(OUT)/aligned/%.rtw $(MODELS)/default.rtwm
	@mkdir -p $(@D)
	$(STEP_cnn_right)

# 5. Scores, on the aligned span only (where the trolley reference exists; the truth too, with
#    --within): profile RMSE against the aligned trolley reference and against the truth; for the
#    CNNs the RMSE of the decoder's and the physics model's ABA against the measured ABA. Every
#    method appends its estimate as the channel 'profile'.
define SCORE_RULES
$(V)/cmp/$(1)/%.decoder.json: TRUST = decoder
$(V)/cmp/$(1)/%.physics.json: TRUST = physics
$(V)/cmp/$(1)/%.ref.json: $(V)/est/$(1)/%.rtw $(OUT)/aligned/%.rtw
	@mkdir -p $$(@D)
	$$(STEP_score)
$(V)/cmp/$(1)/%.truth.json: $(V)/est/$(1)/%.rtw $(OUT)/truth/%.rtw $(OUT)/aligned/%.rtw
	@mkdir -p $$(@D)
	$$(STEP_score_truth)
$(V)/cmp/$(1)/%.decoder.json: $(V)/est/$(1)/%.rtw $(OUT)/aligned/%.rtw
	@mkdir -p $$(@D)
	$$(STEP_score_aba)
$(V)/cmp/$(1)/%.physics.json: $(V)/est/$(1)/%.rtw $(OUT)/aligned/%.rtw
	@mkdir -p $$(@D)
	$$(STEP_score_aba)
endef
$(foreach m,$(METHODS),$(eval $(call SCORE_RULES,$(m))))

SCORES := $(foreach m,$(METHODS),$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).ref.json $(V)/cmp/$(m)/$(j).truth.json)) \
          $(foreach m,cnn cnn_nophys,$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).decoder.json $(V)/cmp/$(m)/$(j).physics.json)) \
          $(foreach m,$(FORWARD),$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).forward.json))

# 5b. The error by band: estimate and reference through the same zero-phase 4th-order
#     Butterworth band-pass (a linear filter of both is that filter of the error), compared on
#     the aligned span. Profile methods against the aligned trolley; forward ones against the ABA.
#     (Both through process substitution: rtw-compare stops reading at the end of the common span.)
BANDS := 1:2 2:5 5:10 10:30 30:100 100:1000
bname = $(subst :,-,$(1))
bargs = --order 4 --bandpass $(subst :, ,$(1))
.SECONDEXPANSION:
define BAND_RULES
$(V)/cmp/%.band_$(call bname,$(1)).json: $(V)/est/%.rtw $$$$(OUT)/aligned/$$$$(notdir $$$$*).rtw
	@mkdir -p $$(@D)
	rtw-compare <(rtw-filter $(call bargs,$(1)) --channel profile -i $$<) <(rtw-filter $(call bargs,$(1)) --channel profile_left -i $(OUT)/aligned/$$(notdir $$*).rtw) --channels profile profile_left --within $(OUT)/aligned/$$(notdir $$*).rtw --json > $$@
$(V)/cmp/fwd_%.fband_$(call bname,$(1)).json: $(V)/est/fwd_%.rtw
	@mkdir -p $$(@D)
	rtw-compare <(rtw-filter $(call bargs,$(1)) --channel aba_predicted --channel aba_left -i $$<) <(rtw-filter $(call bargs,$(1)) --channel aba_left -i $$<) --channels aba_predicted aba_left --json > $$@
endef
$(foreach b,$(BANDS),$(eval $(call BAND_RULES,$(b))))
BAND_SCORES := $(foreach b,$(BANDS),$(foreach m,$(METHODS),$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).band_$(call bname,$(b)).json)) \
               $(foreach m,$(FORWARD),$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).fband_$(call bname,$(b)).json)))

# 6. The table and the figures like the paper's 5 (training), 6 (test) and 7 (test, no physics).
R := $(V)/results
FIGURES := $(R)/fig5_train.png $(R)/fig6_test.png $(R)/fig7_test_nophys.png $(R)/fig8_test_smooth.png
# Panel 1 the profile (the estimate drawn first, the true one on top; grey where profile_valid
# is 0, the +-2 SD band where profile_sd exists), panels 2-3 the ABA, and a zoom of 1 s in the
# middle of the aligned span, where the detail can be seen.
FIG = rtw-plot -o $@ --title "$(2)" --panel-title "Profile (mm): the estimate$(7) and the trolley reference; grey: not valid" $(1):profile:estimate $(5):$(3):trolley --panel $(1):aba_decoder:decoder $(1):$(4):measured --panel-title "ABA (m/s^2): the decoder's, from the estimated profile, and the measured" --panel $(1):aba_physics:physics $(1):$(4):measured --panel-title "ABA (m/s^2): the physics model's (the estimate's second time derivative) and the measured" --zoom $$(./cut_pieces.py --span $(6) --middle 1)
$(R)/fig5_train.png: $(V)/est/train/$(FIRST_TRAIN).rtw $(OUT)/aligned/$(FIRST_TRAIN).rtw
	@mkdir -p $(@D)
	$(call FIG,$<,Training journey $(FIRST_TRAIN)$(,) right rail$(,) physics-informed CNN,profile_right,aba_right,$<,$(OUT)/aligned/$(FIRST_TRAIN).rtw)
$(R)/fig6_test.png: $(V)/trust/cnn/$(FIRST_TEST).rtw $(OUT)/aligned/$(FIRST_TEST).rtw
	@mkdir -p $(@D)
	$(call FIG,$<,Test journey $(FIRST_TEST)$(,) left rail$(,) physics-informed CNN,profile_left,aba_left,$(OUT)/aligned/$(FIRST_TEST).rtw,$(OUT)/aligned/$(FIRST_TEST).rtw, with its +-2 SD band)
$(R)/fig7_test_nophys.png: $(V)/trust/cnn_nophys/$(FIRST_TEST).rtw $(OUT)/aligned/$(FIRST_TEST).rtw
	@mkdir -p $(@D)
	$(call FIG,$<,Test journey $(FIRST_TEST)$(,) left rail$(,) CNN without the physics term,profile_left,aba_left,$(OUT)/aligned/$(FIRST_TEST).rtw,$(OUT)/aligned/$(FIRST_TEST).rtw, with its +-2 SD band)
# The model-based twin (row (i)) on the same journey: its profile with its posterior SD band, and
# the speed its prior follows.
$(R)/fig8_test_smooth.png: $(V)/trust/smooth/$(FIRST_TEST).rtw $(OUT)/aligned/$(FIRST_TEST).rtw
	@mkdir -p $(@D)
	rtw-plot -o $@ --title "Test journey $(FIRST_TEST), left rail, quarter-car smoother (Kalman/RTS)" --panel-title "Profile (mm): the estimate +-2 SD (its posterior) and the trolley; grey: not valid" $<:profile:estimate $(word 2,$^):profile_left:trolley --panel $<:speed:speed --panel-title "Speed (m/s), which the smoother's prior follows" --zoom $$(./cut_pieces.py --span $(word 2,$^) --middle 1)
, := ,

# The drift curve rtw-align found for the first test journey, against the true position error.
$(R)/fig_drift.png: $(OUT)/aligned/$(FIRST_TEST).rtw drift_curve.py
	@mkdir -p $(@D)
	./drift_curve.py --report $(OUT)/aligned/$(FIRST_TEST).json --aligned $< --truth-journey $(S)/truth/journey_$(FIRST_TEST).rtw --parameters $(S)/truth/parameters.csv | rtw-convert --from csv --axis distance --domain space --units 'mm mm mm - -' -o $(V)/drift_$(FIRST_TEST).rtw
	rtw-plot -o $@ --title "Test journey $(FIRST_TEST): position correction about the rigid shift (mm)" $(V)/drift_$(FIRST_TEST).rtw:local_shift:local $(V)/drift_$(FIRST_TEST).rtw:fitted:fitted $(V)/drift_$(FIRST_TEST).rtw:true:true --panel $(V)/drift_$(FIRST_TEST).rtw:peak:"correlation peak" $(V)/drift_$(FIRST_TEST).rtw:accepted:accepted

# rtw-align's residual position error, drift mode and --rigid, on every journey (a table of
# results/alignment.md; the README shows it), and the drift figure: `make alignment` after the
# demo (not part of it, so that the demo runs exactly the steps workflow/Snakefile runs).
$(OUT)/aligned_rigid/%.rtw: $(OUT)/pre/%.rtw $(S)/reference.rtw
	@mkdir -p $(@D)
	$(STEP_align) --rigid
ALL_J = $(TRAIN_J) $(VAL_J) $(TEST_J)
# The vehicle's phase delay that steps.mk's ALIGN gives rtw-align (--phase-delay), measured on the
# training and validation journeys only, against their truth: `make calibration` prints it.
.PHONY: calibration
calibration: $(foreach j,$(TRAIN_J) $(VAL_J),$(OUT)/pre/$(j).rtw $(OUT)/truth/$(j).rtw) calibrate_delay.py
	@./calibrate_delay.py --synth $(S) --pre $(OUT)/pre --truth $(OUT)/truth 2> /dev/null
$(R)/alignment.md: $(foreach j,$(ALL_J),$(OUT)/aligned/$(j).rtw $(OUT)/aligned_rigid/$(j).rtw $(OUT)/truth/$(j).rtw) align_accuracy.py
	@mkdir -p $(@D)
	./align_accuracy.py --synth $(S) --aligned $(OUT)/aligned --rigid $(OUT)/aligned_rigid --truth $(OUT)/truth --markdown $@ > /dev/null

$(R)/summary.md: $(SCORES) $(BAND_SCORES) $(S)/manifest.csv $(FIGURES) study_summary.py
	./study_summary.py --manifest $(S)/manifest.csv --scores $(V)/cmp --methods "$(METHODS)" --forward "$(FORWARD)" --bands "$(BANDS)" --bands-csv $(R)/bands.csv --csv $(R)/summary.csv -o $@

# 6b. Trust (docs/trust.md): every estimator appends profile_valid; profile_sd comes from an SD
#     model fitted by rtw-calibrate on the left rail of the training and validation journeys (the
#     same estimates the workflow makes, est/), against their aligned trolley reference. The test
#     journeys are estimated once more with it (trust/), scored against the truth over the whole
#     journey (data/trust_score.py), and the same on 3 s pieces of their aligned span, each run
#     alone (pieces/: a short pass). Make-only: the workflow has no split to calibrate on.
CAL_J     = $(TRAIN_J) $(VAL_J)
STEPOF_oracle := wiener
IN_dint       :=
IN_dint_sensor = $(S)/sensor.txt
IN_qcar        = $(OUT)/qcar.params
IN_smooth      = $(OUT)/smooth.params $(S)/sensor.txt $(OUT)/smooth_fitted.prior
IN_smooth_oo   = $(OUT)/smooth_oo.params $(S)/sensor.txt $(OUT)/smooth_oo_fitted.prior
STEPOF_smooth_oo := smooth
# The smoother's SD is its own posterior: no SD model is fitted for it.
OWN_SD        := smooth smooth_oo
IN_wiener      = $(OUT)/wiener.response
IN_oracle      = $(OUT)/oracle.response
IN_cnn         = $(MODELS)/default.rtwm
IN_cnn_nophys  = $(MODELS)/nophys.rtwm
# Four 3 s pieces of each test journey's aligned span, spread evenly over it (apart on the
# default data set, whose shortest span, 25 km/h over the 100 m segment, holds four).
PIECE_K := 0 1 2 3
PIECES   = $(foreach j,$(TEST_J),$(foreach k,$(PIECE_K),$(j)_$(k)))
$(OUT)/pieces/%.list: $(OUT)/pre/%.rtw $(OUT)/aligned/%.rtw cut_pieces.py
	@mkdir -p $(@D)
	./cut_pieces.py --span $(word 2,$^) --seconds 3 --count $(words $(PIECE_K)) --out $(OUT)/pieces/$* $< > $@
$(foreach j,$(TEST_J),$(foreach k,$(PIECE_K),$(eval $(OUT)/pieces/$(j)_$(k).rtw: $(OUT)/pieces/$(j).list ;)))
define TRUST_RULES
$(V)/sd/$(1).sd: $(foreach j,$(CAL_J),$(V)/est/$(1)/$(j).rtw $(OUT)/aligned/$(j).rtw)
	@mkdir -p $$(@D)
	rtw-calibrate --input aba_left --reference profile_left $(foreach j,$(CAL_J),$(V)/est/$(1)/$(j).rtw:$(OUT)/aligned/$(j).rtw) -o $$@
$(V)/trust/$(1)/%.rtw: $(OUT)/pre/%.rtw $(IN_$(1)) $(if $(filter $(1),$(OWN_SD)),,$(V)/sd/$(1).sd)
	@mkdir -p $$(@D)
	$$(STEP_$(or $(STEPOF_$(1)),$(1))) $(if $(filter $(1),$(OWN_SD)),,--sd-model $$(lastword $$^))
$(V)/pieces/$(1)/%.rtw: $(OUT)/pieces/%.rtw $(IN_$(1)) $(if $(filter $(1),$(OWN_SD)),,$(V)/sd/$(1).sd)
	@mkdir -p $$(@D)
	$$(STEP_$(or $(STEPOF_$(1)),$(1))) $(if $(filter $(1),$(OWN_SD)),,--sd-model $$(lastword $$^))
$(V)/trust/$(1).csv: $(foreach j,$(TEST_J),$(V)/trust/$(1)/$(j).rtw $(OUT)/truth/$(j).rtw $(OUT)/aligned/$(j).rtw) $$(foreach p,$$(PIECES),$(V)/pieces/$(1)/$$(p).rtw) trust_score.py
	./trust_score.py --method $(1) --est $(V)/trust/$(1) --truth $(OUT)/truth --aligned $(OUT)/aligned --journeys $(TEST_J) --pieces $(V)/pieces/$(1) > $$@
endef
$(foreach m,$(METHODS),$(eval $(call TRUST_RULES,$(m))))
$(R)/trust.md: $(foreach m,$(METHODS),$(V)/trust/$(m).csv) trust_score.py
	@mkdir -p $(@D)
	./trust_score.py --table --csv $(R)/trust.csv $(foreach m,$(METHODS),$(V)/trust/$(m).csv) > $@

# The calibration's default features, chosen on the training journeys and checked on the
# validation ones (docs/trust.md, "Why these features"): double integration's SD model fitted
# on the training journeys with and without the estimate's power below 1 Hz, scored on the
# validation journeys: `make trust-features` after the demo.
FEATURES_without := input:1:2,input:2:5,input:5:10,input:10:30,input:30:100,input:100:1000,estimate:1:2
FEATURES_with    := $(FEATURES_without),estimate:0:1
define FEATURE_RULES
$(V)/features/$(1).sd: $(foreach j,$(TRAIN_J),$(V)/est/dint/$(j).rtw $(OUT)/aligned/$(j).rtw)
	@mkdir -p $$(@D)
	rtw-calibrate --input aba_left --reference profile_left --features $(FEATURES_$(1)) $(foreach j,$(TRAIN_J),$(V)/est/dint/$(j).rtw:$(OUT)/aligned/$(j).rtw) -o $$@
$(V)/features/$(1)/%.rtw: $(OUT)/pre/%.rtw $(V)/features/$(1).sd
	@mkdir -p $$(@D)
	$$(STEP_dint) --sd-model $$(lastword $$^)
$(V)/features/$(1).csv: $(foreach j,$(VAL_J),$(V)/features/$(1)/$(j).rtw $(OUT)/truth/$(j).rtw $(OUT)/aligned/$(j).rtw) trust_score.py
	./trust_score.py --method "dint, $(1) the estimate below 1 Hz, validation journeys" --est $(V)/features/$(1) --truth $(OUT)/truth --aligned $(OUT)/aligned --journeys $(VAL_J) > $$@
endef
$(foreach f,with without,$(eval $(call FEATURE_RULES,$(f))))
.PHONY: trust-features trust-features-results
trust-features: ; $(MAKE) RUN=demo MODELS=models trust-features-results
trust-features-results: $(V)/features/without.csv $(V)/features/with.csv
	@cat $^

# 7. Condition (rtw-defects, rtw-roughness): the defects of both rails from the ABA of each test
#    journey, and of all of them fused; the left rail's defects and roughness from the CNN's profile,
#    the aligned trolley reference and the true profile; scored against truth/defects.csv and the
#    true profile's spectra (data/condition_score.py).
C       := $(V)/condition
CD      := $(OUT)/condition
TEST_AL  = $(patsubst %,$(OUT)/aligned/%.rtw,$(TEST_J))
TEST_CNN = $(patsubst %,$(C)/est_cnn/%.rtw,$(TEST_J))
# Condition is judged on the aligned journeys, whose positions rtw-align corrected (the study's
# estimates run on whole journeys with the positions as recorded, drift and all): the CNN and
# double integration once more on them.
$(C)/est_cnn/%.rtw: $(OUT)/aligned/%.rtw $(MODELS)/default.rtwm
	@mkdir -p $(@D)
	$(STEP_cnn)
$(C)/est_dint/%.rtw: $(OUT)/aligned/%.rtw
	@mkdir -p $(@D)
	$(STEP_dint)
# ... and the strongest simple baseline and the information limit, for the roughness: the Wiener
# filter (e) and the oracle.
$(C)/est_wiener/%.rtw: $(OUT)/aligned/%.rtw $(OUT)/wiener.response
	@mkdir -p $(@D)
	$(STEP_wiener)
$(C)/est_oracle/%.rtw: $(OUT)/aligned/%.rtw $(OUT)/oracle.response
	@mkdir -p $(@D)
	$(STEP_wiener)
$(CD)/aba/fused.csv: $(TEST_AL)
	@mkdir -p $(@D)
	rtw-defects $^ -o $@
$(CD)/aba/%.csv: $(OUT)/aligned/%.rtw
	@mkdir -p $(@D)
	rtw-defects $< --marks $(@:.csv=.marks.rtw) -o $@
$(CD)/trolley/fused.csv: $(TEST_AL)
	@mkdir -p $(@D)
	rtw-defects --channel profile_left $^ -o $@
$(CD)/trolley/%.csv: $(OUT)/aligned/%.rtw
	@mkdir -p $(@D)
	rtw-defects --channel profile_left $< -o $@
$(CD)/truth.csv: $(S)/truth/profile.rtw
	@mkdir -p $(@D)
	rtw-defects --channel profile_left --channel profile_right $< -o $@
$(C)/cnn/fused.csv: $(TEST_CNN)
	@mkdir -p $(@D)
	rtw-defects --channel profile:left $^ -o $@
$(C)/cnn/%.csv: $(C)/est_cnn/%.rtw
	@mkdir -p $(@D)
	rtw-defects --channel profile:left $< -o $@
# Roughness per 20 m section: the CNN's and the double integration's profile, the trolley, the truth.
$(C)/rough_cnn/%.csv: $(C)/est_cnn/%.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile -i $< -o $@
$(C)/rough_dint/%.csv: $(C)/est_dint/%.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile -i $< -o $@
$(C)/rough_wiener/%.csv: $(C)/est_wiener/%.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile -i $< -o $@
$(C)/rough_oracle/%.csv: $(C)/est_oracle/%.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile -i $< -o $@
$(CD)/rough_trolley/%.csv: $(OUT)/aligned/%.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile_left -i $< -o $@
$(CD)/rough_truth.csv: $(S)/truth/profile.rtw
	@mkdir -p $(@D)
	rtw-roughness --channel profile_left -i $< -o $@
# ... and the spectral route from the ABA (rtw-roughness --from-aba): the transfer fitted on the
# training journeys' right rail (ABA and trolley, aligned), the lines no rail causes left out:
# the gear mesh of the vehicle (2 pi 0.5 m / 70 teeth and its second harmonic) and the sleeper
# spacing (0.6 m and 0.3 m); then the left rail's ABA of each test journey, scored per speed
# class with the profile spectra above.
ROUGH_LINES := --line 0.0448799 --line 0.0224399 --line 0.6 --line 0.3
$(CD)/roughness.transfer: $(patsubst %,$(OUT)/aligned/%.rtw,$(TRAIN_J))
	@mkdir -p $(@D)
	rtw-roughness --fit-transfer $(TRAIN_FILES) --channel aba_right --reference profile_right --lowpass 1000 $(ROUGH_LINES) -o $@
$(CD)/rough_aba/%.csv: $(OUT)/aligned/%.rtw $(CD)/roughness.transfer
	@mkdir -p $(@D)
	rtw-roughness --from-aba --transfer $(word 2,$^) --lowpass 1000 --channel aba_left -i $< -o $@
ROUGH_ABA := $(foreach j,$(TEST_J),$(CD)/rough_aba/$(j).csv)
ROUGH_BASELINES := $(foreach m,wiener oracle,$(foreach j,$(TEST_J),$(C)/rough_$(m)/$(j).csv))
$(R)/roughness_aba.md: $(ROUGH_ABA) $(CONDITION) $(ROUGH_BASELINES) $(S)/manifest.csv roughness_score.py scoring.py
	./roughness_score.py --manifest $(S)/manifest.csv --truth $(CD)/rough_truth.csv --method "ABA (spectral)=$(CD)/rough_aba" --method CNN=$(C)/rough_cnn --method "Wiener filter=$(C)/rough_wiener" --method "oracle=$(C)/rough_oracle" --method "double integration=$(C)/rough_dint" --method trolley=$(CD)/rough_trolley --journeys $(TEST_J) --csv $(R)/roughness_error.csv -o $@
# The spectral route alone, scored against the truth (for a data set without the CNN's or the
# double integration's condition runs, such as another seed's): `make roughness-aba`.
$(R)/roughness_aba_only.md: $(ROUGH_ABA) $(CD)/rough_truth.csv $(S)/manifest.csv roughness_score.py scoring.py
	./roughness_score.py --manifest $(S)/manifest.csv --truth $(CD)/rough_truth.csv --method "ABA (spectral)=$(CD)/rough_aba" --journeys $(TEST_J) --csv $(R)/roughness_aba_only.csv -o $@
CONDITION := $(CD)/aba/fused.csv $(CD)/trolley/fused.csv $(C)/cnn/fused.csv $(CD)/truth.csv $(CD)/rough_truth.csv \
  $(foreach j,$(TEST_J),$(CD)/aba/$(j).csv $(CD)/trolley/$(j).csv $(C)/cnn/$(j).csv \
    $(C)/rough_cnn/$(j).csv $(C)/rough_dint/$(j).csv $(CD)/rough_trolley/$(j).csv)
CFIGURES := $(R)/defects_test.png $(R)/roughness_test.png
$(R)/defects_test.png: $(CD)/aba/$(FIRST_TEST).csv
	@mkdir -p $(@D)
	rtw-plot -o $@ --title "Test journey $(FIRST_TEST): ABA and the defects rtw-defects marks (depth$(,) + a dip)" $(CD)/aba/$(FIRST_TEST).marks.rtw:aba_left:left --panel $(CD)/aba/$(FIRST_TEST).marks.rtw:defect_left:left --panel $(CD)/aba/$(FIRST_TEST).marks.rtw:aba_right:right --panel $(CD)/aba/$(FIRST_TEST).marks.rtw:defect_right:right
$(R)/roughness_test.png: $(C)/rough_cnn/$(FIRST_TEST).csv $(C)/rough_dint/$(FIRST_TEST).csv $(CD)/rough_trolley/$(FIRST_TEST).csv $(CD)/rough_truth.csv $(CD)/rough_aba/$(FIRST_TEST).csv
	@mkdir -p $(@D)
	rtw-plot --xy --log-x --reverse-x --xlabel "wavelength (m)" --ylabel "dB re 1 um" -o $@ --title "Left rail roughness$(,) section 20-40 m$(,) test journey $(FIRST_TEST)" $(C)/rough_cnn/$(FIRST_TEST).csv:wavelength:s20:CNN $(CD)/rough_truth.csv:wavelength:s20:truth $(C)/rough_dint/$(FIRST_TEST).csv:wavelength:s20:"double integration" $(CD)/rough_trolley/$(FIRST_TEST).csv:wavelength:s20:trolley $(CD)/rough_aba/$(FIRST_TEST).csv:wavelength:s20:"from the ABA (spectral)" $(CD)/rough_truth.csv:wavelength:limit:"ISO 3095 limit"
$(R)/condition.md: $(CONDITION) $(CFIGURES) $(S)/manifest.csv condition_score.py
	./condition_score.py --manifest $(S)/manifest.csv --truth $(S)/truth/defects.csv --aba $(CD)/aba --left CNN=$(C)/cnn --left trolley=$(CD)/trolley --left-once "true profile=$(CD)/truth.csv" --rough CNN=$(C)/rough_cnn --rough "double integration=$(C)/rough_dint" --rough trolley=$(CD)/rough_trolley --rough-truth $(CD)/rough_truth.csv --csv $(R)/defects.csv --roughness-csv $(R)/roughness.csv --readme $(R)/condition_readme.md -o $@

# Section indices (rtw-indices, 20 m sections) of every profile method's estimate and of the
# true profile at the same frames, both put on the track by the recorded positions
# (paste_channels.py), so that a section's indices differ by the estimate's error alone; scored
# per speed class by indices_score.py.
INDICES := $(foreach m,$(METHODS) truth,$(foreach j,$(TEST_J),$(C)/indices/$(m)/$(j).csv))
$(C)/indices/truth/%.csv: $(OUT)/truth/%.rtw $(OUT)/pre/%.rtw paste_channels.py
	@mkdir -p $(@D)
	./paste_channels.py -o /dev/stdout $(word 2,$^):position $(word 2,$^):speed $<:profile_left=profile | rtw-indices --section 20 --channel profile -o $@
$(C)/indices/%.csv: $(V)/est/%.rtw
	@mkdir -p $(@D)
	rtw-indices --section 20 --channel profile -i $< -o $@
$(R)/indices.md: $(INDICES) $(S)/manifest.csv indices_score.py scoring.py
	./indices_score.py --manifest $(S)/manifest.csv --truth $(C)/indices/truth $(foreach m,$(METHODS),--method $(m)=$(C)/indices/$(m)) --journeys $(TEST_J) --csv $(R)/indices_error.csv -o $@

# The error spectra of the profile methods against the trolley (Welch over the test journeys'
# aligned spans; data/error_spectra.py) and their figure: `make spectra` after the demo.
ESTIMATES = $(foreach m,$(METHODS),$(foreach j,$(TEST_J),$(V)/est/$(m)/$(j).rtw))
$(R)/error_spectra.csv: $(ESTIMATES) $(patsubst %,$(OUT)/aligned/%.rtw,$(TEST_J)) error_spectra.py
	@mkdir -p $(@D)
	./error_spectra.py --manifest $(S)/manifest.csv --est $(V)/est --aligned $(OUT)/aligned --methods "$(METHODS)" -o $@
$(R)/fig_error_spectra.png: $(R)/error_spectra.csv
	rtw-plot --xy --log-x --xlabel "frequency (Hz)" --ylabel "dB re 1 mm^2/Hz" -o $@ --title "Error spectra against the trolley profile$(,) test journeys$(,) left rail" $(foreach c,trolley dint qcar cnn wiener oracle,$<:frequency:$(c):$(c))

.PHONY: summary alignment spectra spectra-results
spectra: ; $(MAKE) RUN=demo MODELS=models spectra-results
spectra-results: $(R)/fig_error_spectra.png
	@echo "figure: $(abspath $<)"
alignment: $(R)/alignment.md $(R)/fig_drift.png
	@cat $<
	@echo "figure: $(abspath $(R)/fig_drift.png)"
summary: $(R)/summary.md $(R)/trust.md
	@cat $^
	@echo "figures: $(abspath $(FIGURES))"
# Not part of the demo (the demo runs exactly the workflow's per-journey steps, which
# tests/programs/workflow.sh checks): run after it.
.PHONY: condition condition-results roughness-aba roughness-aba-results
roughness-aba: ; $(MAKE) RUN=demo MODELS=models roughness-aba-results
roughness-aba-results: $(R)/roughness_aba_only.md
	@cat $<
condition: ; $(MAKE) RUN=demo MODELS=models condition-results
condition-results: $(R)/condition.md $(R)/roughness_aba.md $(R)/indices.md
	@cat $^
	@echo "figures: $(abspath $(CFIGURES))"

# The track map (rtw-map, make -C data map) after the demo: the test journeys' estimates of the
# CNN and the Wiener filter (trust/: with their SD and validity, at the recorded positions),
# fused for 1, 2, 4 and all passes, registered by rtw-map itself; scored against the truth on the
# true track (data/map_score.py), and the map of all passes drawn.
MAP_METHODS := cnn wiener
MAP_SPACE   := $() $()
MAP_ALL      = $(V)/map/cnn/$(subst $(MAP_SPACE),-,$(strip $(TEST_J))).rtw
$(R)/map.md: $(foreach m,$(MAP_METHODS),$(foreach j,$(TEST_J),$(V)/trust/$(m)/$(j).rtw)) map_score.py $(S)/manifest.csv
	@mkdir -p $(@D)
	./map_score.py --synth $(S) $(foreach m,$(MAP_METHODS),--method $(m)=$(V)/trust/$(m)) --journeys $(TEST_J) --out $(V)/map --csv $(R)/map.csv -o $@
$(R)/fig_map.png: $(R)/map.md
	rtw-plot -o $@ --title "Left rail$(,) the CNN's estimates of the $(words $(TEST_J)) test journeys fused by rtw-map (journey $(FIRST_TEST)'s positions)" $(MAP_ALL):profile:map --panel $(MAP_ALL):profile_sd:SD --panel $(MAP_ALL):passes:passes
.PHONY: map map-results
map: ; $(MAKE) RUN=demo MODELS=models map-results
map-results: $(R)/map.md $(R)/fig_map.png
	@cat $<
	@echo "figure: $(abspath $(R)/fig_map.png)"

# The data-efficiency study (make -C data -j2 efficiency), after the demo.
include efficiency.mk

clean:
	rm -rf $(OUT)
