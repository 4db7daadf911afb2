# Everything `mograd` does, as a library the tests link too; the program is main.cpp alone.
file(GLOB_RECURSE train_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER train_sources EXCLUDE REGEX "/cli/main\\.cpp$")
add_library(mograd_train ${train_sources})
target_link_libraries(mograd_train PUBLIC mograd_optim mograd_layers CLI11::CLI11 hdf5::hdf5)

add_executable(mograd cli/main.cpp)
target_link_libraries(mograd PRIVATE mograd_train)
