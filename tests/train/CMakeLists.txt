file(GLOB train_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_train ${train_tests})
find_package(nlohmann_json 3 REQUIRED)  # test_gbt_file.cpp writes XGBoost's JSON models
target_link_libraries(test_train PRIVATE mograd_train GTest::gtest_main nlohmann_json::nlohmann_json)
# The h5py halves run once each, under the h5py_interop.* fixtures below (they need the
# other half's file); the by-hand Table 4.2 run needs the thesis corpus (see its comment).
gtest_discover_tests(test_train TEST_FILTER "-H5pyInterop.*:Nonrecurrent.DISABLED_*")
# Committed test data (PyTorch references, CSV fixtures) is read from the source tree.
target_compile_definitions(test_train PRIVATE MOGRAD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# h5py interop, both directions (tests/train/h5py_interop.py; needs python3-h5py):
# python writes -> C++ reads, and C++ writes -> python checks. Files live in the build dir.
set(h5py_dir ${CMAKE_CURRENT_BINARY_DIR}/h5py_interop)
file(MAKE_DIRECTORY ${h5py_dir})
set(h5py_script ${CMAKE_CURRENT_SOURCE_DIR}/h5py_interop.py)
add_test(NAME h5py_interop.python_writes COMMAND /usr/bin/python3 ${h5py_script} write ${h5py_dir}/from_h5py.h5)
set_tests_properties(h5py_interop.python_writes PROPERTIES FIXTURES_SETUP h5py_from_python)
add_test(NAME h5py_interop.cpp_reads COMMAND test_train --gtest_filter=H5pyInterop.ReadsPythonFile)
set_tests_properties(h5py_interop.cpp_reads PROPERTIES FIXTURES_REQUIRED h5py_from_python
                     ENVIRONMENT MOGRAD_H5PY_IN=${h5py_dir}/from_h5py.h5)
add_test(NAME h5py_interop.cpp_writes COMMAND test_train --gtest_filter=H5pyInterop.WritesFileForPython)
set_tests_properties(h5py_interop.cpp_writes PROPERTIES FIXTURES_SETUP h5py_from_cpp
                     ENVIRONMENT MOGRAD_H5PY_OUT=${h5py_dir}/from_mograd.h5)
add_test(NAME h5py_interop.python_checks COMMAND /usr/bin/python3 ${h5py_script} check ${h5py_dir}/from_mograd.h5)
set_tests_properties(h5py_interop.python_checks PROPERTIES FIXTURES_REQUIRED h5py_from_cpp)
