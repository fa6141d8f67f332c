# Sanitizer checks (issue 8). In the TSan build (POCKETING_SANITIZE=thread):
# tsan_canary races on purpose, and each mode's ctest passes only when TSan,
# with tests/sanitizers/tsan.supp in effect, reports the race in
# tsan_canary.cc: the suppressions hide gRPC's own races, not ours.
if(POCKETING_SANITIZE STREQUAL "thread")
  find_package(gRPC CONFIG REQUIRED)
  add_executable(tsan_canary tsan_canary.cc)
  target_link_libraries(tsan_canary PRIVATE gRPC::grpc++ Threads::Threads)
  foreach(mode threads grpc-callback)
    add_test(NAME tsan_canary.${mode} COMMAND tsan_canary ${mode})
    set_tests_properties(tsan_canary.${mode} PROPERTIES
      LABELS sanitizer TIMEOUT 60
      ENVIRONMENT "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp halt_on_error=1"
      PASS_REGULAR_EXPRESSION "SUMMARY: ThreadSanitizer: data race [^\n]*tsan_canary.cc")
  endforeach()
  pocketing_test_needs(LABELS sanitizer TARGETS tsan_canary)
endif()
