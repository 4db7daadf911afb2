# Everything `mograd` does, as a library the tests link too; the program is main.cpp alone.
file(GLOB_RECURSE train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER train_sources EXCLUDE REGEX "/cli/main\\.cpp$")
# dist/ is chosen by hand below: the MPI glue, or without MPI the one-process session.
file(GLOB dist_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dist/*.cpp)
list(REMOVE_ITEM train_sources ${dist_sources})
list(FILTER train_sources EXCLUDE REGEX "^${CMAKE_CURRENT_SOURCE_DIR}/serve/")  # mograd_serve, below
add_library(mograd_train ${train_sources})
target_link_libraries(mograd_train PUBLIC mograd_optim mograd_layers CLI11::CLI11 hdf5::hdf5)
find_package(nlohmann_json 3 REQUIRED)  # Debian's nlohmann-json3-dev: the GBT file's checks (models/gbt_file.cpp)
target_link_libraries(mograd_train PRIVATE nlohmann_json::nlohmann_json)
if(MPI_CXX_FOUND)
  target_sources(mograd_train PRIVATE dist/launched_by_mpirun.cpp dist/mpi_ranks.cpp dist/rank_session_mpi.cpp)
  target_link_libraries(mograd_train PRIVATE MPI::MPI_CXX)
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
