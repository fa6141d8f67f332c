# Load generator (issue 8): drives a real pocketd on loopback. The short run
# below is a ctest test (label: load); docs/reliability.md ("Load") gives the longer
# command and its figures.
add_library(pocketing_load STATIC load_client.cc pocketd_process.cc)
target_include_directories(pocketing_load PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_load PUBLIC pocketing_proto absl::strings absl::str_format
  absl::statusor Threads::Threads)

add_executable(load_generator load_generator.cc)
target_link_libraries(load_generator PRIVATE pocketing_load)
add_dependencies(load_generator pocketd)

add_test(NAME load_generator_short
  COMMAND load_generator --pocketd=$<TARGET_FILE:pocketd> --streams=6 --seconds=8 --deadline=60
    --workers=2 --queue=4 --max-grid-nodes=262144 --mix=small:5,islands:3,large:2,invalid:1
    --cancel-fraction=0.1 --log=${CMAKE_CURRENT_BINARY_DIR}/load_generator_short.log)
set_tests_properties(load_generator_short PROPERTIES LABELS load TIMEOUT 180)
pocketing_test_needs(LABELS load TARGETS load_generator)
