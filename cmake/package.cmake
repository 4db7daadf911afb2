# The library as a package: `cmake --install build --prefix <prefix>` puts the libraries, their
# headers (laid out as in the tree: "autograd/ops.h", "layers/lstm.h", ...), the `mograd`
# program and a CMake package in <prefix>, and a project outside the tree then builds with
#   find_package(mograd 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE mograd::mograd)
# (examples/ is such a project; tests/examples/installed_package.cmake builds it so).
include(CMakePackageConfigHelpers)

# mograd::mograd is the whole C++ API, checkpoints included; mograd::tensor ... mograd::optim
# are its layers for a program that wants less (each links the ones below it).
add_library(mograd_package INTERFACE)
target_link_libraries(mograd_package INTERFACE mograd_train)
add_library(mograd::mograd ALIAS mograd_package)  # the same name in the tree (examples/)
set(mograd_libraries tensor autograd layers optim train)
foreach(name IN LISTS mograd_libraries)
  set_target_properties(mograd_${name} PROPERTIES EXPORT_NAME ${name})
endforeach()
set_target_properties(mograd_options PROPERTIES EXPORT_NAME options)
set_target_properties(mograd_package PROPERTIES EXPORT_NAME mograd)

set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/mograd)
list(TRANSFORM mograd_libraries PREPEND mograd_ OUTPUT_VARIABLE library_targets)
install(TARGETS mograd_options ${library_targets} mograd_package EXPORT mogradTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS mograd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The headers of those libraries, less the program's own: its subcommands (train/cli/, `live`)
# include CLI11, the MPI glue includes mpi.h, and train/serve/ is mograd_serve's, which is
# not installed.
install(DIRECTORY ${mograd_libraries} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h"
        REGEX "/train/(cli|serve)$" EXCLUDE
        PATTERN "live_command.h" EXCLUDE
        PATTERN "mpi_ranks.h" EXCLUDE)
install(EXPORT mogradTargets NAMESPACE mograd:: DESTINATION ${config_dir})

configure_package_config_file(cmake/mogradConfig.cmake.in ${PROJECT_BINARY_DIR}/mogradConfig.cmake
                              INSTALL_DESTINATION ${config_dir})
# Before 1.0 a minor version may change the API: 0.1.x serves a request for 0.1, not for 0.2.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mogradConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mogradConfig.cmake ${PROJECT_BINARY_DIR}/mogradConfigVersion.cmake
        DESTINATION ${config_dir})
