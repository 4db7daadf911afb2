file(GLOB layer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_layers ${layer_tests})
target_link_libraries(test_layers PRIVATE mograd_layers GTest::gtest_main)
gtest_discover_tests(test_layers)
# test_op_coverage.cpp reads the sources' record() calls.
target_compile_definitions(test_layers PRIVATE MOGRAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
