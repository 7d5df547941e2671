# Per-channel statistics and the summaries of rtw-info and rtw-compare.
target_sources(rtw PRIVATE select.cpp stats.cpp summary.cpp)
