target_sources(rtw PRIVATE profile.cpp vehicle.cpp journey.cpp route.cpp dataset.cpp line.cpp
               files.cpp sensor.cpp options.cpp)
target_link_libraries(rtw PUBLIC ${RTW_SUNDIALS_TARGETS})
