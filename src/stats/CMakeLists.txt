# Per-channel statistics and the summaries of rtw-info and rtw-compare.
target_sources(rtw PRIVATE stats.cpp summary.cpp)
