# pocketing_fixtures: reference problems with exact answers, for tests and benchmarks.
add_library(pocketing_fixtures STATIC fixtures.cc)
target_link_libraries(pocketing_fixtures PUBLIC pocketing_core)
