# Benchmarks. Each prints JSON lines; bench/run.sh runs the whole suite (see
# docs/performance.md). Nothing here is installed or linked into what ships.
add_executable(fmm_bench fmm_bench.cc)
target_link_libraries(fmm_bench PRIVATE pocketing_core pocketing_fixtures)

add_executable(accuracy_bench accuracy_bench.cc)
target_link_libraries(accuracy_bench PRIVATE pocketing_core pocketing_fixtures)

add_executable(speed_bench speed_bench.cc)
target_link_libraries(speed_bench PRIVATE pocketing_core pocketing_fixtures)

# The node-layout experiment of docs/performance.md (not part of the suite).
add_executable(layout_probe layout_probe.cc)
target_link_libraries(layout_probe PRIVATE pocketing_core)
if(POCKETING_BUILD_TESTS)
  foreach(rows 2 4 8)
    add_test(NAME layout_probe_rows_${rows}_same_field
             COMMAND layout_probe --side 101 --rows ${rows} --check)
    set_tests_properties(layout_probe_rows_${rows}_same_field PROPERTIES LABELS bench TIMEOUT 60)
  endforeach()
endif()

# The queue-order experiment of docs/performance.md (not part of the suite).
add_executable(order_probe order_probe.cc)
target_link_libraries(order_probe PRIVATE pocketing_core pocketing_fixtures)
if(POCKETING_BUILD_TESTS)
  add_test(NAME order_probe_march_is_untidy_by_one_bucket COMMAND order_probe --side 401 --check)
  set_tests_properties(order_probe_march_is_untidy_by_one_bucket PROPERTIES LABELS bench TIMEOUT 60)
endif()

# The Clipper peer (Boost Software License), only when libpolyclipping-dev is
# installed.
find_path(POCKETING_CLIPPER_INCLUDE_DIR polyclipping/clipper.hpp)
find_library(POCKETING_CLIPPER_LIBRARY polyclipping)
if(POCKETING_CLIPPER_INCLUDE_DIR AND POCKETING_CLIPPER_LIBRARY)
  add_executable(clipper_bench clipper_bench.cc)
  target_include_directories(clipper_bench SYSTEM PRIVATE ${POCKETING_CLIPPER_INCLUDE_DIR})
  target_link_libraries(clipper_bench PRIVATE pocketing_fixtures ${POCKETING_CLIPPER_LIBRARY})
else()
  message(STATUS "libpolyclipping-dev not found: clipper_bench is not built")
endif()

# bench/run.sh --smoke runs every program once on its smallest problem, with
# the programs of this build: proof that the suite still works (its numbers
# mean nothing). Needs the peers too (scripts/install-deps.sh installs them).
if(POCKETING_BUILD_TESTS AND TARGET clipper_bench)
  add_test(NAME bench_smoke
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --smoke --bin-dir ${CMAKE_CURRENT_BINARY_DIR}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/smoke-results)
  set_tests_properties(bench_smoke PROPERTIES LABELS bench TIMEOUT 300)
endif()
