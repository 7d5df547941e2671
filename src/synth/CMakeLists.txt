target_sources(rtw PRIVATE profile.cpp vehicle.cpp journey.cpp dataset.cpp sensor.cpp line.cpp
               options.cpp)
target_link_libraries(rtw PUBLIC ${RTW_SUNDIALS_TARGETS})
