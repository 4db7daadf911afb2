# mograd_bench: one file per kernel family, each timing mograd against a reference in the
# same run; main.cpp prints the ratios (so benchmark::benchmark, not benchmark_main).
find_package(benchmark REQUIRED)

add_executable(mograd_bench
  main.cpp
  bench_gemm.cpp
  bench_elementwise.cpp
  bench_conv1d.cpp
  bench_graph.cpp
  bench_lstm.cpp
  bench_stream.cpp)
target_link_libraries(mograd_bench PRIVATE mograd_train benchmark::benchmark)
