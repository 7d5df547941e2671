target_sources(rtw PRIVATE plot.cpp options.cpp)
target_link_libraries(rtw PUBLIC opencv_core opencv_imgproc opencv_imgcodecs)
