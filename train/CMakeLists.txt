# Everything `mograd` does, as a library the tests link too; the program is main.cpp alone.
file(GLOB_RECURSE train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER train_sources EXCLUDE REGEX "/cli/main\\.cpp$")
# dist/ is chosen by hand below: the MPI glue, or without MPI the one-process session.
file(GLOB dist_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dist/*.cpp)
list(REMOVE_ITEM train_sources ${dist_sources})
list(FILTER train_sources EXCLUDE REGEX "^${CMAKE_CURRENT_SOURCE_DIR}/serve/")  # mograd_serve, below
add_library(mograd_train ${train_sources})
# The commit a report names (report/machine.cpp), taken at build time: the binary may be
# copied and run anywhere, and the tree may move on after it was built.
set(build_commit_header ${CMAKE_CURRENT_BINARY_DIR}/generated/mograd_build_commit.h)
add_custom_target(mograd_build_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${build_commit_header} -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/build_commit.cmake
  BYPRODUCTS ${build_commit_header} VERBATIM)
add_dependencies(mograd_train mograd_build_commit)
target_include_directories(mograd_train PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# CLI11 is the program's (the train/cli/ commands, whose headers are not installed) and
# header-only: an installed mograd_train does not need it.
target_link_libraries(mograd_train PUBLIC mograd_optim mograd_layers $<BUILD_INTERFACE:CLI11::CLI11>)

# Libraries that only mograd_train's .cpp files use. A program linking the installed (static)
# library needs their files but none of their headers, so the package names the files found
# here instead of having its users' CMake find each package again (FindHDF5 would want a C
# compiler, which a C++ project need not enable).
function(mograd_train_uses_privately target)  # ARGN: the library files
  target_link_libraries(mograd_train PRIVATE $<BUILD_INTERFACE:${target}> INTERFACE "$<INSTALL_INTERFACE:${ARGN}>")
endfunction()
mograd_train_uses_privately(hdf5::hdf5 ${HDF5_C_LIBRARIES})  # io/hdf5_file.cpp
find_package(nlohmann_json 3 REQUIRED)  # Debian's nlohmann-json3-dev: the GBT file's checks (models/gbt_file.cpp)
mograd_train_uses_privately(nlohmann_json::nlohmann_json)  # header-only: no files
if(MPI_CXX_FOUND)
  target_sources(mograd_train PRIVATE dist/launched_by_mpirun.cpp dist/mpi_ranks.cpp dist/rank_session_mpi.cpp)
  mograd_train_uses_privately(MPI::MPI_CXX ${MPI_CXX_LIBRARIES})
else()
  target_sources(mograd_train PRIVATE dist/launched_by_mpirun.cpp dist/rank_session_single.cpp)
endif()

# XGBoost's C API, for the GBT baseline (models/gbt.cpp). Found by hand: Debian's
# libxgboost-dev ships a CMake config, but it also imports the `xgboost` program of another
# package, so find_package(xgboost) fails without that one installed.
find_path(XGBOOST_INCLUDE_DIR xgboost/c_api.h)
find_library(XGBOOST_LIBRARY xgboost)
if(NOT XGBOOST_INCLUDE_DIR OR NOT XGBOOST_LIBRARY)
  message(FATAL_ERROR "XGBoost not found (xgboost/c_api.h, libxgboost.so): install Debian's libxgboost-dev "
                      "(scripts/install-deps does)")
endif()
target_include_directories(mograd_train PRIVATE ${XGBOOST_INCLUDE_DIR})
target_link_libraries(mograd_train PRIVATE ${XGBOOST_LIBRARY})

add_subdirectory(serve)
add_executable(mograd cli/main.cpp)
target_link_libraries(mograd PRIVATE mograd_serve)
