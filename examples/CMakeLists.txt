# levels_demo: the public API (include/pocketing/pocketing.h) on the paper's
# Fig. 10 pocket, printing each level.
add_executable(levels_demo levels_demo.cc)
target_link_libraries(levels_demo PRIVATE pocketing::pocketing)
