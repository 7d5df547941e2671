# Trust in an estimate: the NAME_valid and NAME_sd companions every estimator appends, the SD
# models and their fit.
target_sources(rtw PRIVATE calibrate.cpp local_power.cpp model.cpp stage.cpp)
