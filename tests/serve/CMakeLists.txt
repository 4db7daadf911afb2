# `mograd serve`: its HTTP API in C++ (test_serve, which also replays fuzz_serve_request's
# seeds and regressions), and the page in a real browser
# (browser_test.py, Debian's headless chromium driven through its DevTools protocol).
add_executable(test_serve test_serve.cpp test_serve_guidance.cpp test_serve_requests.cpp test_serve_fuzz_replay.cpp)
target_link_libraries(test_serve PRIVATE mograd_serve GTest::gtest_main)
target_compile_definitions(test_serve PRIVATE MOGRAD_FUZZ_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz")
gtest_discover_tests(test_serve DISCOVERY_TIMEOUT 60)

# The files `mograd serve` starts with in the browser test and the benchmark.
add_executable(serve_fixture serve_fixture.cpp)
target_link_libraries(serve_fixture PRIVATE mograd_train)

# --host: an address other than loopback's own is served with a warning (127.0.0.2 is this
# machine's, on loopback, but not one the program knows as local-only), a wildcard is refused
# before anything is loaded. The server is stopped with SIGTERM once it prints its URL; a
# refusal that no longer happens is cut short by timeout.
set(serve_cli_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_host)
file(MAKE_DIRECTORY ${serve_cli_dir})
add_test(NAME serve.cli_host COMMAND sh -c
  "set -e; cd ${serve_cli_dir}; M=$<TARGET_FILE:mograd>
   rm -f out.txt err.txt wildcard.txt
   $<TARGET_FILE:serve_fixture> . 32
   $M --threads 1 serve --model model.h5 --in take.h5 --host 127.0.0.2 --port 0 > out.txt 2> err.txt & pid=$!
   for i in $(seq 600); do grep -q 'open http://' out.txt && break; kill -0 $pid; sleep 0.1; done
   kill -TERM $pid; wait $pid
   grep -q '^mograd serve: warning: listening on 127.0.0.2, not only this machine: anyone who can reach it can read and write files under ' err.txt
   grep -q '^mograd serve: open http://127.0.0.2:[0-9]*/$' out.txt && grep -q '^mograd serve: stopped$' out.txt
   for host in 0.0.0.0 ::; do
     if timeout 10 $M serve --model model.h5 --in take.h5 --host $host --port 0 > /dev/null 2> wildcard.txt; then exit 1; fi
     grep -qF \"mograd: error: serve: --host must be one address of this machine (its LAN address, say), not '$host'\" wildcard.txt
   done")
set_tests_properties(serve.cli_host PROPERTIES TIMEOUT 120)

# Debian's python3 (python3-websocket is a Debian package), as the h5py interop tests use.
find_program(CHROMIUM chromium)
set(debian_python /usr/bin/python3)
if(CHROMIUM AND EXISTS ${debian_python})
  execute_process(COMMAND ${debian_python} -c "import websocket" RESULT_VARIABLE no_websocket OUTPUT_QUIET ERROR_QUIET)
  if(no_websocket EQUAL 0)
    add_test(NAME serve.browser
             COMMAND ${debian_python} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py --mograd $<TARGET_FILE:mograd>
                     --fixture $<TARGET_FILE:serve_fixture> --chromium ${CHROMIUM}
                     --work ${CMAKE_CURRENT_BINARY_DIR}/browser)
    set_tests_properties(serve.browser PROPERTIES TIMEOUT 120 LABELS browser)
  else()
    message(STATUS "serve.browser skipped: python3-websocket is not installed (scripts/install-deps installs it)")
  endif()
else()
  message(STATUS "serve.browser skipped: chromium or /usr/bin/python3 not found (scripts/install-deps installs them)")
endif()
