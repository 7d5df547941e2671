target_sources(rtw PRIVATE cli.cpp)
