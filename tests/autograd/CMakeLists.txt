add_executable(test_autograd
  test_engine.cpp
  test_gradcheck_detects.cpp
  test_gradcheck_ops.cpp
  test_wgan_gp.cpp)
target_link_libraries(test_autograd PRIVATE mograd_autograd GTest::gtest_main)
gtest_discover_tests(test_autograd)
