
find_package(benchmark REQUIRED)
add_executable(bench_nn bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE rtw::rtw benchmark::benchmark)
