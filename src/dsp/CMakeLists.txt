# dsp: Butterworth filtering, polyphase resampling, integration, time <-> space mapping.
target_sources(rtw PRIVATE fir.cpp filter.cpp resample.cpp integrate.cpp domain.cpp domain_stream.cpp glitch.cpp channels.cpp stages.cpp)
target_link_libraries(rtw PUBLIC opencv_core)
