target_sources(rtw PRIVATE xcorr.cpp drift.cpp align.cpp)
target_link_libraries(rtw PUBLIC opencv_core)
