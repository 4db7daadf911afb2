# The `mograd` program as users call it.
add_test(NAME cli.gradcheck_all COMMAND mograd gradcheck)
set_tests_properties(cli.gradcheck_all PROPERTIES PASS_REGULAR_EXPRESSION "[0-9]+ passed, 0 failed")

add_test(NAME cli.gradcheck_json COMMAND mograd gradcheck --json conv1d leaky_relu)
set_tests_properties(cli.gradcheck_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\\{\"op\": \"conv1d\", \"order\": 1, \"max_abs_err\": [0-9.e-]+, \"max_rel_err\": [0-9.e-]+, \"pass\": true\\}")

add_test(NAME cli.gradcheck_unknown_op COMMAND mograd gradcheck no_such_op)
set_tests_properties(cli.gradcheck_unknown_op PROPERTIES WILL_FAIL TRUE)

add_test(NAME cli.bad_thread_count COMMAND ${CMAKE_COMMAND} -E env MOGRAD_THREADS=zero $<TARGET_FILE:mograd> gradcheck add)
set_tests_properties(cli.bad_thread_count PROPERTIES WILL_FAIL TRUE)
