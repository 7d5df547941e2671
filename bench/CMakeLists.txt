# Benchmarks (Google Benchmark): speed figures of the README come from these.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(WARNING "Google Benchmark not found (libbenchmark-dev): benchmarks not built")
  return()
endif()
function(rtw_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rtw::rtw benchmark::benchmark)
endfunction()

rtw_add_benchmark(bench_align bench_align.cpp)
rtw_add_benchmark(bench_dsp bench_dsp.cpp)
# rtw-qcar (model): simulate, invert, fit in seconds of journey per second of wall time.
rtw_add_benchmark(bench_qcar bench_qcar.cpp)
rtw_add_benchmark(bench_nn bench_nn.cpp)
