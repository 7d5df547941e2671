# The stage driver every streaming program runs through, and the output-channel policy.
target_sources(rtw PRIVATE stage.cpp companions.cpp)
