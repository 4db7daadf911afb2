# The commands of the `mograd` program, as a library the tests link too.
add_library(mograd_train
  cli/gradcheck_command.cpp
  cli/json.cpp)
target_link_libraries(mograd_train PUBLIC mograd_optim mograd_autograd CLI11::CLI11)

add_executable(mograd cli/main.cpp)
target_link_libraries(mograd PRIVATE mograd_train)
