# Every .cpp here is part of the library (one file per layer family).
file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(mograd_layers ${layer_sources})
target_link_libraries(mograd_layers PUBLIC mograd_autograd)
