# pocketing_core: the solver. Plain C++ (Abseil for Status only): no gRPC, no
# logging.
add_library(pocketing_core STATIC
  geometry.cc
  pocket.cc
  initialization.cc
  fast_marcher.cc
  contour.cc
  exact_offset.cc
  toolpath.cc
  coverage.cc
  machining.cc
  region.cc
  internal/feature_index.cc
  internal/topology_refine.cc
  internal/node_array.cc
)
target_include_directories(pocketing_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_core PUBLIC absl::status absl::statusor absl::strings
                                            absl::flat_hash_map)
set_target_properties(pocketing_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
