# The RTW stream format (rtw-stream(5)): the one reader and the one writer of its bytes.
target_sources(rtw PRIVATE stream.cpp)
