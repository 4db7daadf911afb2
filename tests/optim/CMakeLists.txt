file(GLOB optim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_optim ${optim_tests})
target_link_libraries(test_optim PRIVATE mograd_optim GTest::gtest_main)
gtest_discover_tests(test_optim)
