add_library(mograd_tensor
  allocation_limit.cpp
  conv1d.cpp
  cpu_features.cpp
  ops_elementwise.cpp
  ops_linalg.cpp
  ops_reduce.cpp
  ops_shape.cpp
  packed_gemv.cpp
  parallel.cpp
  random.cpp
  shape.cpp
  storage_pool.cpp
  tensor.cpp
  tile_gemm.cpp)
target_link_libraries(mograd_tensor PUBLIC mograd_options Eigen3::Eigen OpenMP::OpenMP_CXX fmt::fmt)
# Only the file that prints it knows the build's -march (a define on every file would
# rebuild them all when it changes, and they have the compiler's own macros).
set_source_files_properties(cpu_features.cpp PROPERTIES COMPILE_DEFINITIONS MOGRAD_ARCH="${MOGRAD_ARCH}")
