# Reliability tests (issue 8): hostile input, faults, SIGTERM under load.
# Label: reliability. In-process servers on 127.0.0.1:0 and pocketd processes
# on loopback only.
add_library(pocketing_reliability_util STATIC bad_input_cases.cc raw_stream.cc)
target_link_libraries(pocketing_reliability_util PUBLIC pocketing_server_test_util
  pocketing_service)

function(pocketing_reliability_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE pocketing_reliability_util pocketing_server_test_util
    pocketing_service pocketing_fixtures GTest::gtest_main ${ARGN})
  pocketing_gtest(${name} LABELS reliability TIMEOUT 300)
endfunction()

pocketing_reliability_test(bad_input_test)

# fault_client: a client in a process of its own, for fault_test to kill or
# freeze.
add_executable(fault_client fault_client.cc)
target_link_libraries(fault_client PRIVATE pocketing_server_test_util)
pocketing_reliability_test(fault_test)
target_compile_definitions(fault_test PRIVATE FAULT_CLIENT_PATH="$<TARGET_FILE:fault_client>")
add_dependencies(fault_test fault_client)

# sigterm_load_test: SIGTERM to a real pocketd under load.
pocketing_reliability_test(sigterm_load_test pocketing_load)
target_compile_definitions(sigterm_load_test PRIVATE POCKETD_PATH="$<TARGET_FILE:pocketd>")
add_dependencies(sigterm_load_test pocketd)

# bad_drawing_test: the bad-input table for drawings (DXF, SVG): each hostile
# drawing's outcome and the place its message names. No server: the readers.
add_executable(bad_drawing_test bad_drawing_test.cc)
target_link_libraries(bad_drawing_test PRIVATE pocketing_client_io GTest::gtest_main)
pocketing_gtest(bad_drawing_test LABELS reliability)
