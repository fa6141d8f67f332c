# Integration tests: the real pocketd and pocket binaries as child processes
# on 127.0.0.1 (every wait bounded, every child reaped). Label: integration.
find_program(POCKETING_INTEGRATION_XMLLINT xmllint)

add_executable(pocket_integration_test pocket_integration_test.cc process_util.cc)
target_link_libraries(pocket_integration_test PRIVATE pocketing_client_io pocketing_runner
  GTest::gtest_main GTest::gmock util)
target_compile_definitions(pocket_integration_test PRIVATE
  POCKETD_PATH="$<TARGET_FILE:pocketd>"
  POCKET_PATH="$<TARGET_FILE:pocket>"
  POCKETING_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  POCKETING_XMLLINT="${POCKETING_INTEGRATION_XMLLINT}"
  POCKETING_VERSION="${PROJECT_VERSION}")
add_dependencies(pocket_integration_test pocketd pocket)
pocketing_gtest(pocket_integration_test LABELS integration TIMEOUT 600)
