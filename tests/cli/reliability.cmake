# Issue 10's reliability items through the program (included by CMakeLists.txt), each a
# script that says what it checks at its top:
#   bad_input.py        every malformed input of docs/reliability.md's "What mograd rejects": one clear
#                       error, a non-zero exit, no crash, no hang, no output file
#   crash_safety.sh     SIGKILL inside checkpoint writes at many points, then --resume;
#                       SIGINT / SIGTERM save and exit 130 / 143, then --resume
#   numerical_guard.sh  a NaN gradient stops every training naming step, terms and
#                       parameter (the last checkpoint kept), or is skipped (--skip-nonfinite)
set(reliability_dir ${CMAKE_CURRENT_BINARY_DIR}/reliability_work)
add_test(NAME cli.bad_input COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bad_input.py $<TARGET_FILE:mograd>
         ${reliability_dir}/bad_input)
add_test(NAME cli.crash_safety COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/crash_safety.sh $<TARGET_FILE:mograd>
         ${reliability_dir}/crash_safety)
add_test(NAME cli.numerical_guard COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/numerical_guard.sh $<TARGET_FILE:mograd>
         ${reliability_dir}/numerical_guard)
set_tests_properties(cli.bad_input cli.crash_safety cli.numerical_guard PROPERTIES TIMEOUT 300)
# output_safety.sh: an output naming an input is refused before any work; symbolic links are
# followed, FIFOs and devices written in place, /dev/full's error reported (issue 22, item 2).
add_test(NAME cli.output_safety COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/output_safety.sh $<TARGET_FILE:mograd>
         ${reliability_dir}/output_safety)
set_tests_properties(cli.output_safety PROPERTIES TIMEOUT 300)
