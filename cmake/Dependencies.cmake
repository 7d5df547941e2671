# The libraries of the design, each found by its own CMake package config. A missing one stops
# the configuration with the Debian package that provides it.
function(rtw_require package debian)
  find_package(${package} ${ARGN} CONFIG QUIET)
  if(NOT ${package}_FOUND)
    message(FATAL_ERROR
      "rtw needs ${package}, which was not found. On Debian 12: apt-get install ${debian} "
      "(or run scripts/install-deps, which installs every package rtw needs).")
  endif()
  message(STATUS "rtw: found ${package} ${${package}_VERSION}")
endfunction()

find_package(Threads REQUIRED)
rtw_require(Eigen3 libeigen3-dev)
rtw_require(SUNDIALS libsundials-dev)
rtw_require(NLopt libnlopt-cxx-dev)
rtw_require(Ceres libceres-dev)
rtw_require(OpenCV libopencv-dev COMPONENTS core imgproc imgcodecs)
if(TARGET NLopt::nlopt_cxx)
  set(RTW_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  set(RTW_NLOPT_TARGET NLopt::nlopt)
endif()
set(RTW_SUNDIALS_TARGETS SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
    SUNDIALS::sunlinsoldense_shared SUNDIALS::sunlinsolband_shared
    SUNDIALS::sunmatrixdense_shared SUNDIALS::sunmatrixband_shared)
