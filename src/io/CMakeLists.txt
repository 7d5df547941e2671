target_sources(rtw PRIVATE io.cpp stream.cpp csv.cpp stats.cpp convert.cpp summary.cpp json.cpp)
