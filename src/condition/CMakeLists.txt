# condition: what a track engineer acts on: isolated defects and roughness spectra along the track.
target_sources(rtw PRIVATE track.cpp defects.cpp defects_marks.cpp defects_run.cpp
                           defects_stream.cpp roughness.cpp roughness_run.cpp)
