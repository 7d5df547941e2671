# dsp: the FFT (fft.cpp), Butterworth filtering, polyphase resampling, integration, time <-> space
# mapping and its position glitches (glitch.cpp).
target_sources(rtw PRIVATE fft.cpp fir.cpp butter.cpp filter.cpp resample.cpp integrate.cpp sensor.cpp domain.cpp domain_stream.cpp glitch.cpp channels.cpp stages.cpp)
target_link_libraries(rtw PUBLIC opencv_core)
