include(GoogleTest)

add_executable(test_tensor
  test_allocation_limit.cpp
  test_conv1d.cpp
  test_elementwise.cpp
  test_linalg.cpp
  test_packed_gemv.cpp
  test_parallel.cpp
  test_random.cpp
  test_reduce.cpp
  test_shape.cpp
  test_shape_ops.cpp
  test_storage_pool.cpp
  test_toolchain.cpp
  test_tensor.cpp
  test_tile_gemm.cpp)
target_link_libraries(test_tensor PRIVATE mograd_tensor GTest::gtest_main)
gtest_discover_tests(test_tensor)

# The thread count must come from MOGRAD_THREADS when it is set.
add_test(NAME tensor.threads_from_environment COMMAND test_tensor --gtest_filter=Threads.FollowMogradThreadsOrUseEveryCore)
set_tests_properties(tensor.threads_from_environment PROPERTIES ENVIRONMENT MOGRAD_THREADS=1)
