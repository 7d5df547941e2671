
# rtw-qcar (model): simulate, invert, fit in seconds of journey per second of wall time.
if(NOT TARGET benchmark::benchmark)
  find_package(benchmark REQUIRED)
endif()
add_executable(bench_qcar bench_qcar.cpp)
target_link_libraries(bench_qcar PRIVATE rtw::rtw benchmark::benchmark)
