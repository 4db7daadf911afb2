add_library(mograd_tensor
  allocation_limit.cpp
  conv1d.cpp
  ops_elementwise.cpp
  ops_linalg.cpp
  ops_reduce.cpp
  ops_shape.cpp
  packed_gemv.cpp
  parallel.cpp
  random.cpp
  shape.cpp
  storage_pool.cpp
  tensor.cpp)
target_link_libraries(mograd_tensor PUBLIC mograd_options Eigen3::Eigen OpenMP::OpenMP_CXX fmt::fmt)
