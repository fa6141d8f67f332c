# Security tests: TLS, mutual TLS, tokens and per-client limits of pocketd,
# with certificates made at test time by the openssl command. Label: security
# (and server). The token parser's unit test is here too.
find_program(OPENSSL_COMMAND openssl)
# Every test here also carries the label security (the directory's LABELS,
# which pocketing_test_needs counts too).
set_property(DIRECTORY APPEND PROPERTY LABELS security)

add_executable(client_auth_test client_auth_test.cc)
target_link_libraries(client_auth_test PRIVATE pocketing_auth GTest::gtest_main)
pocketing_gtest(client_auth_test LABELS server TIMEOUT 60)

add_executable(pocketd_flags_security_test pocketd_flags_security_test.cc)
target_link_libraries(pocketd_flags_security_test PRIVATE pocketing_service GTest::gtest_main)
pocketing_gtest(pocketd_flags_security_test LABELS server TIMEOUT 60)

if(OPENSSL_COMMAND)
  add_executable(security_test security_test.cc)
  target_link_libraries(security_test PRIVATE pocketing_server_test_util pocketing_service
    pocketing_client GTest::gtest_main)
  target_compile_definitions(security_test PRIVATE
    MAKE_TEST_CERTS="${CMAKE_CURRENT_SOURCE_DIR}/make_test_certs.sh")
  pocketing_gtest(security_test LABELS server TIMEOUT 120)
else()
  message(WARNING "openssl not found: the TLS tests (security_test) are not built; "
    "scripts/install-deps.sh installs it")
endif()

if(OPENSSL_COMMAND)
  add_executable(pocketd_security_process_test pocketd_security_process_test.cc
    ${PROJECT_SOURCE_DIR}/tests/integration/process_util.cc)
  target_link_libraries(pocketd_security_process_test PRIVATE GTest::gtest_main util)
  target_include_directories(pocketd_security_process_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(pocketd_security_process_test PRIVATE
    POCKETD_PATH="$<TARGET_FILE:pocketd>"
    POCKET_PATH="$<TARGET_FILE:pocket>"
    POCKETING_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MAKE_TEST_CERTS="${CMAKE_CURRENT_SOURCE_DIR}/make_test_certs.sh")
  add_dependencies(pocketd_security_process_test pocketd pocket)
  pocketing_gtest(pocketd_security_process_test LABELS server TIMEOUT 180)
endif()

# metrics_test.py (labels security and metrics, not server: the sanitizer
# stages build no `pocket` for it): pocketd --metrics-listen scraped and parsed with
# python3-prometheus-client's parser (skipped, exit 77, without it).
find_program(POCKETING_SECURITY_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(POCKETING_SECURITY_PYTHON3)
  add_test(NAME pocketd_metrics_test
    COMMAND ${POCKETING_SECURITY_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.py
      $<TARGET_FILE:pocketd> $<TARGET_FILE:pocket> ${PROJECT_SOURCE_DIR})
  set_tests_properties(pocketd_metrics_test PROPERTIES LABELS "security;metrics" TIMEOUT 180
    SKIP_RETURN_CODE 77)
  pocketing_test_needs(LABELS security metrics TARGETS pocketd pocket)
endif()
