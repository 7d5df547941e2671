target_sources(rtw PRIVATE xcorr.cpp)
target_link_libraries(rtw PUBLIC opencv_core)
