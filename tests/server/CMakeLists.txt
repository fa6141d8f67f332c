# Server tests: unit tests of the runner and pool, and pocketd in process on
# 127.0.0.1:0 through the generated stub. Label: server. Each test is bounded
# (TIMEOUT); the whole label runs in well under 2 minutes on 2 cores.
add_library(pocketing_server_test_util STATIC server_test_util.cc)
target_link_libraries(pocketing_server_test_util PUBLIC pocketing_service GTest::gtest)

function(pocketing_server_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE pocketing_server_test_util pocketing_service
    pocketing_fixtures GTest::gtest_main)
  pocketing_gtest(${name} LABELS server TIMEOUT 60)
endfunction()

pocketing_server_test(convert_test)
pocketing_server_test(validation_test)
pocketing_server_test(job_runner_test)
pocketing_server_test(worker_pool_test)
pocketing_server_test(pocketd_flags_test)
pocketing_server_test(pocketing_service_test)
pocketing_server_test(pocketd_process_test)
target_compile_definitions(pocketd_process_test PRIVATE POCKETD_PATH="$<TARGET_FILE:pocketd>")
add_dependencies(pocketd_process_test pocketd)
