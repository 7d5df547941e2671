# CSV and raw samples to and from streams.
target_sources(rtw PRIVATE csv.cpp convert.cpp)
