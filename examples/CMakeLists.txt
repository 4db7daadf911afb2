# The C++ example of docs/library.md, built and run as a test so that it cannot rot, and the
# page's copy of it checked against this file.
add_executable(train_tiny_model train_tiny_model.cpp)
target_link_libraries(train_tiny_model PRIVATE mograd_train)

if(MOGRAD_BUILD_TESTS)
  add_test(NAME examples.train_tiny_model COMMAND sh -c
    "set -e; rm -f tiny.h5; $<TARGET_FILE:train_tiny_model> tiny.h5; test -s tiny.h5")
  set_tests_properties(examples.train_tiny_model PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # docs/library.md shows this file whole, in the ```cpp block that starts with its name.
  add_test(NAME examples.docs_show_train_tiny_model COMMAND /usr/bin/python3 -c "
import sys
page, source = (open(p).read() for p in sys.argv[1:3])
start = page.index('```cpp\\n// examples/train_tiny_model.cpp') + len('```cpp\\n')
block = page[start:page.index('```', start)]
sys.exit(0 if block == source else 'docs/library.md: the train_tiny_model.cpp block differs from examples/train_tiny_model.cpp')
" ${PROJECT_SOURCE_DIR}/docs/library.md ${CMAKE_CURRENT_SOURCE_DIR}/train_tiny_model.cpp)
endif()
