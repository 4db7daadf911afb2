file(GLOB layer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_layers ${layer_tests})
target_link_libraries(test_layers PRIVATE mograd_layers GTest::gtest_main)
# Reference files (e.g. PyTorch parity) are read from the source tree.
target_compile_definitions(test_layers PRIVATE MOGRAD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(test_layers)
