# Benchmarks. Each prints JSON lines; bench/run.sh runs the whole suite (see
# docs/performance.md). Nothing here is installed or linked into what ships.
add_executable(fmm_bench fmm_bench.cc)
target_link_libraries(fmm_bench PRIVATE pocketing_core pocketing_fixtures)

add_executable(accuracy_bench accuracy_bench.cc)
target_link_libraries(accuracy_bench PRIVATE pocketing_core pocketing_fixtures)

add_executable(speed_bench speed_bench.cc)
target_link_libraries(speed_bench PRIVATE pocketing_core pocketing_fixtures)

# The fixed cost of a tiny job, itemised (issue 27).
add_executable(fixed_cost_bench fixed_cost_bench.cc)
target_link_libraries(fixed_cost_bench PRIVATE pocketing_core pocketing_fixtures pocketing_runner)

# The JSON-lines writer against protobuf's printer, on one job (issue 27).
add_executable(jsonl_bench jsonl_bench.cc)
target_link_libraries(jsonl_bench PRIVATE pocketing_client_io pocketing_runner)

# Small jobs through pocketd on loopback: throughput and latency with C
# concurrent clients (issue 27). The C++ client is tests/load's; a test
# build defines its library there, a build without tests here.
if(NOT POCKETING_BUILD_TESTS)
  add_library(pocketing_load STATIC ${PROJECT_SOURCE_DIR}/tests/load/load_client.cc
              ${PROJECT_SOURCE_DIR}/tests/load/pocketd_process.cc)
  target_include_directories(pocketing_load PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(pocketing_load PUBLIC pocketing_proto absl::strings absl::str_format
                        absl::statusor Threads::Threads)
endif()
add_executable(load_bench load_bench.cc)
target_link_libraries(load_bench PRIVATE pocketing_load)
target_compile_definitions(load_bench PRIVATE POCKETING_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(load_bench pocketd)
if(POCKETING_BUILD_TESTS)
  # The small-job programs run, and refuse bad flags with their usage.
  add_test(NAME fixed_cost_bench_runs COMMAND fixed_cost_bench --repeats 3 --warmup 1)
  set_tests_properties(fixed_cost_bench_runs PROPERTIES PASS_REGULAR_EXPRESSION
                       "\"levels\":1,\"vertices\":4,")
  add_test(NAME jsonl_bench_same_bytes_as_protobuf
           COMMAND jsonl_bench --input ${PROJECT_SOURCE_DIR}/examples/fig10_two_islands.json)
  set_tests_properties(jsonl_bench_same_bytes_as_protobuf PROPERTIES PASS_REGULAR_EXPRESSION
                       "\"identical\":true")
  add_test(NAME load_bench_short COMMAND load_bench --pocketd $<TARGET_FILE:pocketd> --clients 2
           --workers 1 --seconds 1 --warmup 0)
  set_tests_properties(load_bench_short PROPERTIES PASS_REGULAR_EXPRESSION "\"violations\":0")
  foreach(bad "fixed_cost_bench;--repeats;0" "fixed_cost_bench;--side;3" "jsonl_bench"
          "load_bench;--clients;8" "load_bench;--pocketd;x;--clients;0")
    list(GET bad 0 program)
    string(REPLACE ";" "_" name "${bad}")
    string(REGEX REPLACE "[^A-Za-z0-9_]" "" name "${name}")
    add_test(NAME bench_usage_${name} COMMAND ${bad})
    set_tests_properties(bench_usage_${name} PROPERTIES PASS_REGULAR_EXPRESSION "usage|must be"
                         LABELS bench TIMEOUT 30)
  endforeach()
  set_tests_properties(fixed_cost_bench_runs jsonl_bench_same_bytes_as_protobuf load_bench_short
                       PROPERTIES LABELS bench TIMEOUT 120)
endif()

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
