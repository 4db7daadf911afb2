add_library(mograd_autograd
  engine.cpp
  gradcheck.cpp
  op_table.cpp
  ops_conv.cpp
  ops_conv_cases.cpp
  ops_elementwise.cpp
  ops_elementwise_cases.cpp
  ops_linalg.cpp
  ops_linalg_cases.cpp
  ops_reduce.cpp
  ops_reduce_cases.cpp
  ops_shape.cpp
  ops_shape_cases.cpp
  record.cpp
  var.cpp)
target_link_libraries(mograd_autograd PUBLIC mograd_tensor)
