add_library(mograd_autograd
  engine.cpp
  gradcheck.cpp
  op_table.cpp
  ops_conv.cpp
  ops_elementwise.cpp
  ops_linalg.cpp
  ops_reduce.cpp
  ops_shape.cpp
  record.cpp
  var.cpp)
target_link_libraries(mograd_autograd PUBLIC mograd_tensor)
