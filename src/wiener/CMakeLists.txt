# The Wiener filter: Welch cross-spectra, the response file, FFT overlap-save (OpenCV's DFT).
target_sources(rtw PRIVATE wiener.cpp stages.cpp)
target_link_libraries(rtw PUBLIC opencv_core)
