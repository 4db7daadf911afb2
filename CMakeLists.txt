cmake_minimum_required(VERSION 3.25)
project(mograd VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

# Release unless told otherwise: every number mograd reports is an optimised build's.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# The instruction set the kernels are compiled for (GCC's -march): `native` is the build
# machine's own (AVX-512 on the CI Xeon); `x86-64-v3` (AVX2 + FMA) runs on most CPUs people
# train on (AMD Zen 2/3, laptops, cloud vCPUs); `x86-64` is the SSE2 baseline every x86-64
# CPU has. The presets of CMakePresets.json build each; `mograd info --cpu` prints what a
# binary was built for and the kernel paths it uses.
# ccache, when the machine has it and no launcher was chosen: CI and the presets build the
# whole tree three or four times from fresh clones, and with the cache's base directory set to
# the source tree a clone elsewhere hits the objects of an earlier build (paths inside the tree
# are hashed relative to it). MOGRAD_CCACHE=OFF builds without it.
option(MOGRAD_CCACHE "Compile through ccache when it is installed" ON)
find_program(MOGRAD_CCACHE_PROGRAM ccache)
if(MOGRAD_CCACHE AND MOGRAD_CCACHE_PROGRAM)
  foreach(lang C CXX)
    if(NOT CMAKE_${lang}_COMPILER_LAUNCHER)
      set(CMAKE_${lang}_COMPILER_LAUNCHER
          ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} ${MOGRAD_CCACHE_PROGRAM})
    endif()
  endforeach()
endif()

set(MOGRAD_ARCH native CACHE STRING "Target instruction set (-march=...): native, x86-64-v3, x86-64, ...")
option(MOGRAD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MOGRAD_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(MOGRAD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; scripts/fuzz-ci)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(fmt REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 CONFIG QUIET)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()

# MPI (Debian's OpenMPI) is optional: when found, `mpirun -np N mograd train cleaner ...`
# spreads a training over processes and machines (train/dist/, docs/distributed.md), and
# tests/dist/ runs in the test suite; without it mograd is one process, as before.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only, not the deprecated C++ bindings
find_package(MPI COMPONENTS CXX)

# Flags and include root every mograd target shares. The installed package exports it too
# (mograd::options, cmake/package.cmake), so it separates what a program compiling mograd's
# headers needs from what only mograd's own build wants.
include(GNUInstallDirs)
add_library(mograd_options INTERFACE)
target_compile_features(mograd_options INTERFACE cxx_std_20)  # the headers are C++20
# -Wno-(maybe-)uninitialized: GCC 12 reports false positives inside its own AVX-512
# intrinsics when Eigen inlines them (a known GCC bug), which would drown real warnings.
# mograd's warnings are for mograd's build, not for the programs of those who install it.
target_compile_options(mograd_options INTERFACE
  "$<BUILD_INTERFACE:-Wall;-Wextra;-Wpedantic;-Wno-maybe-uninitialized;-Wno-uninitialized>")
# The -march reaches programs built against an installed mograd as well: its headers hold
# inline SIMD code (tensor/simd.h's packets, whose width fixes the layout of packed weights and
# the register tiles), which must be compiled for the instruction set the library was.
if(MOGRAD_ARCH)
  target_compile_options(mograd_options INTERFACE -march=${MOGRAD_ARCH})
endif()
# GCC 12's SLP vectoriser miscompiles some constants when tuning for AVX-512: with
# -O2 -march=native, `std::vector<double> v{1, 1, 0, 0}` holds {1, 1, 1, 1}. Eigen's
# kernels use explicit SIMD packets, so turning SLP off costs them nothing; it is off for
# every target so that all of them compile the same code, and for a program compiling the
# headers with GCC too (the compiler that program uses decides). tests/tensor/test_toolchain.cpp
# is the canary.
target_compile_options(mograd_options INTERFACE $<$<CXX_COMPILER_ID:GNU>:-fno-tree-slp-vectorize>)
# Headers are included as "tensor/tensor.h", "autograd/var.h", ... from the top, in the
# source tree as in an installed include/.
target_include_directories(mograd_options INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

add_subdirectory(tensor)
add_subdirectory(autograd)
add_subdirectory(layers)
add_subdirectory(optim)
add_subdirectory(train)
include(cmake/package.cmake)  # mograd::mograd, and what `cmake --install` puts in a prefix

if(MOGRAD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(examples)  # docs/library.md's C++ example, a project of its own (tests/examples/)
if(MOGRAD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MOGRAD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
