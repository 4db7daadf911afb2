# The C++ example of docs/library.md (examples/): built in the tree and run, built against an
# installed copy of mograd and run, and the page's copy of it checked against the file.
set(example_dir ${PROJECT_SOURCE_DIR}/examples)
set(work_dir ${CMAKE_CURRENT_BINARY_DIR})

add_test(NAME examples.train_tiny_model COMMAND sh -c
  "set -e; rm -f tiny.h5; $<TARGET_FILE:train_tiny_model> tiny.h5; test -s tiny.h5")
set_tests_properties(examples.train_tiny_model PROPERTIES WORKING_DIRECTORY ${work_dir})

# `cmake --install` into a fresh prefix, then examples/ configured by a fresh CMake that knows
# only that prefix, built, and run (installed_package.cmake says what it checks). The example
# is compiled and linked as this build's own programs are (a sanitizer build's libraries need
# the sanitizer's runtime, for one): these settings preload that CMake's cache.
string(TOUPPER "${CMAKE_BUILD_TYPE}" type)
set(settings "")
foreach(name CMAKE_BUILD_TYPE CMAKE_CXX_COMPILER CMAKE_CXX_COMPILER_LAUNCHER CMAKE_CXX_FLAGS
             CMAKE_CXX_FLAGS_${type} CMAKE_EXE_LINKER_FLAGS CMAKE_EXE_LINKER_FLAGS_${type})
  string(APPEND settings "set(${name} \"${${name}}\" CACHE STRING \"\")\n")
endforeach()
file(WRITE ${work_dir}/build_settings.cmake "${settings}")
add_test(NAME examples.installed_package COMMAND ${CMAKE_COMMAND}
  -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK=${work_dir}/installed
  -DGENERATOR=${CMAKE_GENERATOR} -DSETTINGS=${work_dir}/build_settings.cmake -DARCH=${MOGRAD_ARCH}
  -P ${CMAKE_CURRENT_SOURCE_DIR}/installed_package.cmake)
set_tests_properties(examples.installed_package PROPERTIES TIMEOUT 300)

# docs/library.md shows the example whole, in the ```cpp block that starts with its name.
add_test(NAME examples.docs_show_train_tiny_model COMMAND /usr/bin/python3 -c "
import sys
page, source = (open(p).read() for p in sys.argv[1:3])
start = page.index('```cpp\\n// examples/train_tiny_model.cpp') + len('```cpp\\n')
block = page[start:page.index('```', start)]
sys.exit(0 if block == source else 'docs/library.md: the train_tiny_model.cpp block differs from examples/train_tiny_model.cpp')
" ${PROJECT_SOURCE_DIR}/docs/library.md ${example_dir}/train_tiny_model.cpp)
