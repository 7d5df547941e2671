# The CVODE integrator shared by the quarter car and the synthetic vehicle-track model.
target_sources(rtw PRIVATE cvode.cpp)
target_link_libraries(rtw PUBLIC ${RTW_SUNDIALS_TARGETS})
