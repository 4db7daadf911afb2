# Optimizers and schedules arrive with the layers issue (see layers/CMakeLists.txt).
add_library(mograd_optim INTERFACE)
target_link_libraries(mograd_optim INTERFACE mograd_layers)
