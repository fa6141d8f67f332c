# Core unit tests: one test file per core module. pocketing_core_test(name
# [label...]): label core and any more given. Label threads marks the tests of
# a job's second thread and of state shared between threads (the TSan stage
# runs them).
function(pocketing_core_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE pocketing_core pocketing_fixtures GTest::gtest_main)
  pocketing_gtest(${name} LABELS core ${ARGN})
endfunction()

pocketing_core_test(grid_test)
pocketing_core_test(geometry_test)
pocketing_core_test(pocket_test)
pocketing_core_test(initialization_test)
pocketing_core_test(fast_marcher_test threads)
pocketing_core_test(contour_test)
pocketing_core_test(toolpath_test threads)
pocketing_core_test(exact_offset_test)
pocketing_core_test(coverage_test)
pocketing_core_test(machining_test)
pocketing_core_test(engagement_test)
pocketing_core_test(topology_refine_test)
pocketing_core_test(api_test)
target_link_libraries(api_test PRIVATE GTest::gmock)
# The demo drawing (examples/plate.svg) through the client's own SVG reader.
target_link_libraries(topology_refine_test PRIVATE pocketing_client_io pocketing_runner)
target_compile_definitions(topology_refine_test PRIVATE POCKETING_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# region_test checks ResolveRegion against an independent boolean, Clipper 6.4
# (libpolyclipping-dev, Boost Software License), linked to this test only.
find_path(POCKETING_CLIPPER_INCLUDE_DIR polyclipping/clipper.hpp)
find_library(POCKETING_CLIPPER_LIBRARY polyclipping)
if(POCKETING_CLIPPER_INCLUDE_DIR AND POCKETING_CLIPPER_LIBRARY)
  pocketing_core_test(region_test)
  target_include_directories(region_test SYSTEM PRIVATE ${POCKETING_CLIPPER_INCLUDE_DIR})
  target_link_libraries(region_test PRIVATE ${POCKETING_CLIPPER_LIBRARY})
else()
  message(STATUS "libpolyclipping-dev not found: region_test is not built")
endif()
