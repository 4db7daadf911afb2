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
  bench_stream.cpp
  bench_packed_gemv.cpp
  bench_blas.cpp)
target_link_libraries(mograd_bench PRIVATE mograd_train benchmark::benchmark ${CMAKE_DL_LIBS})

# `mograd edit` on a 202-frame take, the thesis's interactive case (< 15 ms): a benchmark of
# its own, with no reference twin for the ratio table above.
add_executable(mograd_bench_edit bench_edit.cpp)
target_link_libraries(mograd_bench_edit PRIVATE mograd_train benchmark::benchmark benchmark::benchmark_main)
