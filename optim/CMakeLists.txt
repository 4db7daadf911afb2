file(GLOB optim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(mograd_optim ${optim_sources})
target_link_libraries(mograd_optim PUBLIC mograd_layers)
