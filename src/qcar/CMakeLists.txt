# The quarter-car model: SUNDIALS CVODE integrates it, NLopt and Ceres fit its parameters.
target_sources(rtw PRIVATE params.cpp statespace.cpp kernels.cpp ode.cpp invert.cpp fit.cpp stages.cpp prior.cpp smoother.cpp smooth.cpp identify.cpp operator.cpp)
target_link_libraries(rtw PUBLIC ${RTW_SUNDIALS_TARGETS} ${RTW_NLOPT_TARGET} Ceres::ceres)
