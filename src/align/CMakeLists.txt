target_sources(rtw PRIVATE xcorr.cpp drift.cpp align.cpp)
