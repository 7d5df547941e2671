# dsp: Butterworth filtering, polyphase resampling, integration, time <-> space mapping.
target_sources(rtw PRIVATE filter.cpp resample.cpp integrate.cpp domain.cpp channels.cpp stages.cpp)
