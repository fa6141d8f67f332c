# Core unit tests: one test file per core module.
function(pocketing_core_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE pocketing_core pocketing_fixtures GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
endfunction()

pocketing_core_test(geometry_test)
pocketing_core_test(pocket_test)
pocketing_core_test(initialization_test)
pocketing_core_test(fast_marcher_test)
pocketing_core_test(contour_test)
pocketing_core_test(toolpath_test)
pocketing_core_test(exact_offset_test)
