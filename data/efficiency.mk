# The data-efficiency study (make -C data -j2 efficiency; not part of the demo): every
# data-driven method trained, with the tools' defaults, on less and less reference data, and
# scored on the test journeys' left rail against the truth. Included by data/Makefile.
#
# Training sets (the right rail; validation always on the validation journeys):
#   nK   the first K training journeys (K = 1, 2, 3 and all)
#   fP   the first P % of the first training journey's aligned span (P = 25, 50)
# Methods: the Wiener filter, the CNN without physics, with the second-derivative physics and
# with the quarter car (fitted, like the study's, on the set's first pair; for fP on the part).
# The CNNs' ABA: the decoder's, the physics model's, and (est/METHOD_qcar) the same quarter car
# run on the other CNNs' profiles, so that the quarter-car CNN's physics ABA has a fair rival.
EFF       := $(OUT)/efficiency
EFF_SETS  := f25 f50 n1 n2 n3 n$(words $(TRAIN_J))
EFF_CNNS  := cnn_none cnn_d2 cnn_qcar
EFF_PHYS_cnn_none := none
EFF_PHYS_cnn_d2   := second-derivative
EFF_PHYS_cnn_qcar := qcar
# A set's journeys and aligned (paired) files.
eff_j       = $(if $(filter f%,$(1)),$(FIRST_TRAIN),$(wordlist 1,$(patsubst n%,%,$(1)),$(TRAIN_J)))
eff_aligned = $(if $(filter f%,$(1)),$(EFF)/$(1)/part_0.rtw,$(patsubst %,$(OUT)/aligned/%.rtw,$(call eff_j,$(1))))
eff_pre     = $(patsubst %,$(OUT)/pre/%.rtw,$(call eff_j,$(1)))

define EFF_SET_RULES
$(EFF)/$(1)/part_0.rtw: $(OUT)/aligned/$(FIRST_TRAIN).rtw cut_pieces.py
	@mkdir -p $$(@D)
	./cut_pieces.py --span $$< --fraction 0.$(patsubst f%,%,$(1)) --out $(EFF)/$(1)/part $$< > /dev/null
$(EFF)/$(1)/wiener.response: $(call eff_aligned,$(1))
	@mkdir -p $$(@D)
	rtw-wiener fit $(patsubst %,--train %,$(call eff_aligned,$(1))) --input aba_right --target profile_right -o $$@
$(EFF)/$(1)/qcar.params: $(firstword $(call eff_aligned,$(1))) $(S)/sensor.txt
	$$(STEP_qcar_fit)
$(EFF)/$(1)/cnn_qcar.rtwm: $(EFF)/$(1)/qcar.params
$(EFF)/$(1)/%.rtwm: $(call eff_aligned,$(1)) $(ALIGNED_TV)
	rtw-train $(patsubst %,--train %,$(call eff_aligned,$(1))) $(VAL_FILES) --train-journeys $(call eff_pre,$(1)) --val-journeys $(patsubst %,$(OUT)/pre/%.rtw,$(VAL_J)) --input aba_right --target profile_right --physics $$(EFF_PHYS_$$*) $$(if $$(filter cnn_qcar,$$*),--params $(EFF)/$(1)/qcar.params) --seed $(SEED) $(if $(EPOCHS),--epochs $(EPOCHS)) $(TRAIN) --log $$@.log -o $$@
$(EFF)/$(1)/est/wiener/%.rtw: $(OUT)/pre/%.rtw $(EFF)/$(1)/wiener.response
	@mkdir -p $$(@D)
	$$(STEP_wiener)
$(foreach m,$(EFF_CNNS),$(EFF)/$(1)/est/$(m)/%.rtw: $(OUT)/pre/%.rtw $(EFF)/$(1)/$(m).rtwm
	@mkdir -p $$(@D)
	$$(STEP_cnn)
)
$(foreach m,cnn_none cnn_d2,$(EFF)/$(1)/est/$(m)_qcar/%.rtw: $(EFF)/$(1)/est/$(m)/%.rtw $(EFF)/$(1)/qcar.params
	@mkdir -p $$(@D)
	rtw-qcar simulate --params $(EFF)/$(1)/qcar.params --method exact --channel profile --name aba_qcar -i $$< -o $$@
)
$(EFF)/$(1)/cmp/%.qcar.json: TRUST = qcar
$(EFF)/$(1)/cmp/%.qcar.json: $(EFF)/$(1)/est/%.rtw $(OUT)/aligned/$$$$(notdir $$$$*).rtw
	@mkdir -p $$(@D)
	$$(STEP_score_aba)
$(EFF)/$(1)/cmp/%.truth.json: $(EFF)/$(1)/est/%.rtw $(OUT)/truth/$$$$(notdir $$$$*).rtw $(OUT)/aligned/$$$$(notdir $$$$*).rtw
	@mkdir -p $$(@D)
	$$(STEP_score_truth)
$(EFF)/$(1)/cmp/%.decoder.json: TRUST = decoder
$(EFF)/$(1)/cmp/%.physics.json: TRUST = physics
$(EFF)/$(1)/cmp/%.decoder.json: $(EFF)/$(1)/est/%.rtw $(OUT)/aligned/$$$$(notdir $$$$*).rtw
	@mkdir -p $$(@D)
	$$(STEP_score_aba)
$(EFF)/$(1)/cmp/%.physics.json: $(EFF)/$(1)/est/%.rtw $(OUT)/aligned/$$$$(notdir $$$$*).rtw
	@mkdir -p $$(@D)
	$$(STEP_score_aba)
endef
$(foreach s,$(EFF_SETS),$(eval $(call EFF_SET_RULES,$(s))))

# Is the quarter car's term too weak at the default lambda? The quarter-car CNN on one journey at
# larger lambda, scored on the validation journeys (left rail, against the trolley): the choice a
# user could make without the test journeys.
EFF_LAMBDAS := 0.01 0.1 1 10
$(EFF)/n1/lambda/cnn_qcar_%.rtwm: $(call eff_aligned,n1) $(ALIGNED_TV) $(EFF)/n1/qcar.params
	@mkdir -p $(@D)
	rtw-train $(patsubst %,--train %,$(call eff_aligned,n1)) $(VAL_FILES) --train-journeys $(call eff_pre,n1) --val-journeys $(patsubst %,$(OUT)/pre/%.rtw,$(VAL_J)) --input aba_right --target profile_right --physics qcar --params $(EFF)/n1/qcar.params --lambda $* --seed $(SEED) $(if $(EPOCHS),--epochs $(EPOCHS)) $(TRAIN) --log $@.log -o $@
eff_model = $(patsubst %/,%,$(dir $(1)))
$(EFF)/n1/lambda/est/%.rtw: $(OUT)/pre/$$(notdir $$*).rtw $(EFF)/n1/lambda/$$(call eff_model,$$*).rtwm
	@mkdir -p $(@D)
	$(STEP_cnn)
$(EFF)/n1/lambda/cmp/%.ref.json: $(EFF)/n1/lambda/est/%.rtw $(OUT)/aligned/$$(notdir $$*).rtw
	@mkdir -p $(@D)
	$(STEP_score)
EFF_LAMBDA_SCORES := $(foreach l,$(EFF_LAMBDAS),$(foreach j,$(VAL_J),$(EFF)/n1/lambda/cmp/cnn_qcar_$(l)/$(j).ref.json))

EFF_SCORES := $(foreach s,$(EFF_SETS),$(foreach j,$(TEST_J), \
                $(foreach m,wiener $(EFF_CNNS),$(EFF)/$(s)/cmp/$(m)/$(j).truth.json) \
                $(foreach m,$(EFF_CNNS),$(EFF)/$(s)/cmp/$(m)/$(j).decoder.json $(EFF)/$(s)/cmp/$(m)/$(j).physics.json) \
                $(foreach m,cnn_none cnn_d2,$(EFF)/$(s)/cmp/$(m)_qcar/$(j).qcar.json)))
# The references that need no training pair of the set: the output-only smoother (no
# reference data at all) and the oracle (hindsight on the test journeys), from the demo's run.
EFF_REFS := $(foreach m,smooth_oo oracle,$(foreach j,$(TEST_J),$(V)/cmp/$(m)/$(j).truth.json))
$(R)/efficiency.csv: $(EFF_SCORES) $(EFF_REFS) $(EFF_LAMBDA_SCORES) efficiency.py
	@mkdir -p $(@D)
	./efficiency.py --dir $(EFF) $(foreach s,$(EFF_SETS),--set $(s) $(call eff_aligned,$(s))) --methods wiener $(EFF_CNNS) --reference smooth_oo=$(V)/cmp/smooth_oo --reference oracle=$(V)/cmp/oracle --journeys $(TEST_J) --lambda-dir $(EFF)/n1/lambda/cmp --lambdas $(EFF_LAMBDAS) --val-journeys $(VAL_J) --csv $@ -o $(R)/efficiency.md
$(R)/efficiency.md: $(R)/efficiency.csv ;
$(R)/fig_efficiency.png: $(R)/efficiency.csv
	rtw-plot --xy --log-x --xlabel "paired training data (s)" --ylabel "profile RMSE against the truth (mm)" -o $@ --title "Data efficiency: test journeys$(,) left rail" $(foreach m,wiener $(EFF_CNNS) smooth_oo oracle,$(R)/efficiency_$(m).csv:training_seconds:rmse_truth_mm:"$(EFF_LABEL_$(m))")
EFF_LABEL_wiener    := Wiener filter
EFF_LABEL_cnn_none  := CNN$(,) no physics
EFF_LABEL_cnn_d2    := CNN$(,) second derivative
EFF_LABEL_cnn_qcar  := CNN$(,) quarter car
EFF_LABEL_smooth_oo := smoother$(,) no reference data
EFF_LABEL_oracle    := oracle$(,) hindsight

.PHONY: efficiency efficiency-results
efficiency: ; $(MAKE) RUN=demo MODELS=models efficiency-results
efficiency-results: $(R)/efficiency.md $(R)/fig_efficiency.png
	@cat $<
	@echo "figure: $(abspath $(R)/fig_efficiency.png)"
