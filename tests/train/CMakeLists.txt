file(GLOB train_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_train ${train_tests})
target_link_libraries(test_train PRIVATE mograd_train GTest::gtest_main)
gtest_discover_tests(test_train)
