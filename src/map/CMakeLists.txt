# map: one track map from many passes, registered to each other and fused per wavelength band.
target_sources(rtw PRIVATE map.cpp compare.cpp run.cpp)
