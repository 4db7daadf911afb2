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
