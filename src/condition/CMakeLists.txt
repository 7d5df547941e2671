# condition: what a track engineer acts on: isolated defects, roughness spectra and geometry
# indices along the track.
target_sources(rtw PRIVATE track.cpp defects.cpp defects_marks.cpp defects_run.cpp
                           defects_stream.cpp roughness.cpp roughness_aba.cpp roughness_run.cpp
                           indices.cpp indices_run.cpp)
