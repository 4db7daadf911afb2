# mograd live (train/live/): the packet, the frame clock, subjects, recordings and the relay
# on 127.0.0.1, in one gtest binary (its own: it counts every allocation the process makes,
# test_allocations.cpp); then the program end to end (live_e2e.sh) and its latency selftest.
file(GLOB live_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_live ${live_tests})
target_link_libraries(test_live PRIVATE mograd_train GTest::gtest_main)
target_compile_definitions(test_live PRIVATE MOGRAD_LIVE_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(test_live PROPERTIES TIMEOUT 60)

set(live_work ${CMAKE_CURRENT_BINARY_DIR}/live_work)
add_test(NAME cli.live_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_e2e.sh $<TARGET_FILE:mograd> ${live_work}/e2e)
set_tests_properties(cli.live_end_to_end PROPERTIES TIMEOUT 180)
add_test(NAME cli.live_says_when_no_packets_arrive COMMAND sh -c
  "$<TARGET_FILE:mograd> live --listen 127.0.0.1:0 --forward 127.0.0.1:9 --stop-after 5 --status-every 0 2>&1 >/dev/null | grep -q 'no packets on 127.0.0.1:'")
set_tests_properties(cli.live_says_when_no_packets_arrive PROPERTIES TIMEOUT 30)
# SIGINT (a Python parent, so it is not ignored as in a background job): flushed, summary, exit 0.
add_test(NAME cli.live_stops_cleanly_on_sigint COMMAND /usr/bin/python3 -c "
import signal, subprocess, sys, time
p = subprocess.Popen([sys.argv[1], 'live', '--listen', '127.0.0.1:0', '--forward', '127.0.0.1:9', '--status-every', '0'],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
time.sleep(1)
p.send_signal(signal.SIGINT)
out, err = p.communicate(timeout=10)
assert p.returncode == 0, (p.returncode, err)
assert 'SIGINT: stopped' in err and '0 datagrams in, 0 frames out, 0 dropped' in out and 'latency' in out, (out, err)
" $<TARGET_FILE:mograd>)
set_tests_properties(cli.live_stops_cleanly_on_sigint PROPERTIES TIMEOUT 30)
add_test(NAME cli.live_selftest_latency COMMAND $<TARGET_FILE:mograd> live --selftest-latency --seconds 2)
set_tests_properties(cli.live_selftest_latency PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
  "forwarded 120, received by the sink 120.*relay latency receive to send: p50 [0-9]+ us, p99 [0-9]+ us.*relay CPU")
add_test(NAME cli.live_refuses_a_bad_forward_address COMMAND $<TARGET_FILE:mograd> live --forward nohost --listen 127.0.0.1:0)
set_tests_properties(cli.live_refuses_a_bad_forward_address PROPERTIES PASS_REGULAR_EXPRESSION "--forward nohost: expected")
