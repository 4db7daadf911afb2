# Module, the layers and the losses arrive with the layers issue; the target exists now so
# that the folder layout and the link order (layers -> autograd) are fixed from the start.
add_library(mograd_layers INTERFACE)
target_link_libraries(mograd_layers INTERFACE mograd_autograd)
