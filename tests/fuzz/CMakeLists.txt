# libFuzzer targets (scripts/fuzz-ci builds and runs them; docs/building.md, "Sanitizers and fuzzing").
# Built only with -DMOGRAD_FUZZ=ON and clang.
#
# What is under test is train/'s readers and their validation: those sources (the I/O, the
# data formats and the cleaner a checkpoint resumes, below) are compiled again here, with
# coverage for the fuzzer and the sanitizers (MOGRAD_FUZZ_FLAGS), into mograd_fuzz_train,
# which the targets link instead of the whole mograd_train (a hundred files the inputs cannot
# reach: CI time). tensor/, autograd/, layers/ and optim/ are built as the build type says
# (scripts/fuzz-ci: -O1, no instrumentation): their Eigen kernels are most of the build's
# time and nothing a file's content steers; ASan still checks every allocation they make
# (malloc is intercepted process-wide). The targets link libFuzzer's main (-fsanitize=fuzzer).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MOGRAD_FUZZ needs clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++ "
                      "(scripts/fuzz-ci does; scripts/install-deps fuzz installs it)")
endif()
set(MOGRAD_FUZZ_FLAGS "-fsanitize=fuzzer-no-link,address,undefined;-fno-sanitize-recover=all;-fno-omit-frame-pointer"
    CACHE STRING "Compile options of the code under test and the fuzz targets (a CMake list)")
set(train ${PROJECT_SOURCE_DIR}/train)
file(GLOB fuzz_train_sources CONFIGURE_DEPENDS ${train}/io/*.cpp ${train}/data/*.cpp ${train}/loop/*.cpp
     ${train}/face/*.cpp ${train}/models/cleaner*.cpp ${train}/models/derivatives.cpp
     ${train}/live/livelink_packet.cpp ${train}/live/live_time.cpp)
add_library(mograd_fuzz_train STATIC ${fuzz_train_sources})
target_link_libraries(mograd_fuzz_train PUBLIC mograd_optim mograd_layers hdf5::hdf5)
target_compile_options(mograd_fuzz_train PRIVATE ${MOGRAD_FUZZ_FLAGS})
foreach(target fuzz_dataset fuzz_checkpoint fuzz_csv fuzz_livelink)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE mograd_fuzz_train)
  target_compile_options(${target} PRIVATE ${MOGRAD_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# `mograd serve`'s request parsing (train/serve/editor_requests.cpp, request_guard.cpp and the
# file_kind it names refused paths with): JSON and paths only, so it needs neither the tensor
# kernels nor HDF5.
find_package(nlohmann_json 3 REQUIRED)
add_library(mograd_fuzz_serve STATIC ${train}/serve/editor_requests.cpp ${train}/serve/request_guard.cpp
            ${train}/io/file_kind.cpp)
target_link_libraries(mograd_fuzz_serve PUBLIC mograd_options fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(mograd_fuzz_serve PRIVATE ${MOGRAD_FUZZ_FLAGS})
add_executable(fuzz_serve_request fuzz_serve_request.cpp)
target_link_libraries(fuzz_serve_request PRIVATE mograd_fuzz_serve)
target_compile_options(fuzz_serve_request PRIVATE ${MOGRAD_FUZZ_FLAGS})
target_link_options(fuzz_serve_request PRIVATE -fsanitize=fuzzer,address,undefined)

# The GBT baseline file (train/models/gbt_file.cpp): JSON checks first, then, for what they
# accept, XGBoost's own loader and a prediction (the crashes and the hang the checks exist for).
find_path(XGBOOST_INCLUDE_DIR xgboost/c_api.h)
find_library(XGBOOST_LIBRARY xgboost)
add_library(mograd_fuzz_gbt STATIC ${train}/models/gbt_file.cpp)
target_link_libraries(mograd_fuzz_gbt PUBLIC mograd_options fmt::fmt nlohmann_json::nlohmann_json)
target_compile_options(mograd_fuzz_gbt PRIVATE ${MOGRAD_FUZZ_FLAGS})
add_executable(fuzz_gbt fuzz_gbt.cpp)
target_include_directories(fuzz_gbt PRIVATE ${XGBOOST_INCLUDE_DIR})
target_link_libraries(fuzz_gbt PRIVATE mograd_fuzz_gbt mograd_fuzz_train ${XGBOOST_LIBRARY})
target_compile_options(fuzz_gbt PRIVATE ${MOGRAD_FUZZ_FLAGS})
target_link_options(fuzz_gbt PRIVATE -fsanitize=fuzzer,address,undefined)
