cmake_minimum_required(VERSION 3.20)
file(READ VERSION RTW_VERSION)
string(STRIP "${RTW_VERSION}" RTW_VERSION)
project(rtw VERSION ${RTW_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RTW_BUILD_TESTS "Build the unit and program tests" ON)
option(RTW_BUILD_BENCHMARKS "Build the benchmarks (needs Google Benchmark)" ON)
option(RTW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)

if(RTW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)  # GCC 12 false positives in std::string (PR 105329)
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/rtw/version.hpp @ONLY)

# librtw: all logic lives here, one source folder per concern.
add_library(rtw STATIC)
add_library(rtw::rtw ALIAS rtw)
target_include_directories(rtw PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rtw PUBLIC Eigen3::Eigen Threads::Threads)
add_subdirectory(src)

add_subdirectory(tools)
add_subdirectory(man)

if(RTW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RTW_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

include(cmake/Install.cmake)
