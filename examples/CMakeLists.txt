# The C++ example of docs/library.md: a project of its own, which builds
# against an installed mograd,
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<mograd's prefix>
# and, added by mograd's own CMakeLists.txt, against the tree's libraries. tests/examples/
# runs it both ways.
cmake_minimum_required(VERSION 3.25)
project(mograd_examples LANGUAGES CXX)

if(NOT TARGET mograd::mograd)  # inside mograd's tree the target is there already
  find_package(mograd 0.1 REQUIRED)
endif()

add_executable(train_tiny_model train_tiny_model.cpp)
target_link_libraries(train_tiny_model PRIVATE mograd::mograd)
