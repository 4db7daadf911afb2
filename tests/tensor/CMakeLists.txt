include(GoogleTest)

add_executable(test_tensor
  test_conv1d.cpp
  test_elementwise.cpp
  test_linalg.cpp
  test_random.cpp
  test_reduce.cpp
  test_shape.cpp
  test_shape_ops.cpp
  test_storage_pool.cpp
  test_toolchain.cpp
  test_tensor.cpp)
target_link_libraries(test_tensor PRIVATE mograd_tensor GTest::gtest_main)
gtest_discover_tests(test_tensor)
