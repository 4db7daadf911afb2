# `mograd serve` (docs/editor.md): the HTTP server, its page, and the subcommand. A library of
# its own above mograd_train, so that nothing below it learns about HTTP.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # Debian's libcpp-httplib-dev
find_package(nlohmann_json 3 REQUIRED)                           # Debian's nlohmann-json3-dev

file(GLOB web_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${web_cpp}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DOUT=${web_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${web_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the editor's page")

file(GLOB serve_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(mograd_serve ${serve_sources} ${web_cpp})
target_link_libraries(mograd_serve PUBLIC mograd_train PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
