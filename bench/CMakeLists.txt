# Benchmarks. Each prints JSON lines; see the README for the commands.
add_executable(fmm_bench fmm_bench.cc)
target_link_libraries(fmm_bench PRIVATE pocketing_core pocketing_fixtures)

add_executable(accuracy_bench accuracy_bench.cc)
target_link_libraries(accuracy_bench PRIVATE pocketing_core pocketing_fixtures)
