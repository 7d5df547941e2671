# The Wiener filter: Welch cross-spectra, the response file, FFT overlap-save (dsp/fft.hpp).
target_sources(rtw PRIVATE wiener.cpp stages.cpp)
