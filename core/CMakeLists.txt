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
  engagement_plan.cc
  region.cc
  internal/feature_index.cc
  internal/topology_refine.cc
  internal/node_array.cc
  internal/material_model.cc
)
# In the tree the repository root is the include path (core/..., server/...);
# installed, only include/ (the public API, include/pocketing/) is.
target_include_directories(pocketing_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(pocketing_core PUBLIC absl::status absl::statusor absl::strings
                                            absl::flat_hash_map)
set_target_properties(pocketing_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The public C++ API (include/pocketing/pocketing.h, implemented by api.cc
# over core's calls). The library is installed and exported as
# pocketing::pocketing (see the top CMakeLists.txt, "Installed package").
target_sources(pocketing_core PRIVATE api.cc)
target_include_directories(pocketing_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pocketing_core PRIVATE absl::str_format)
set_target_properties(pocketing_core PROPERTIES EXPORT_NAME pocketing)
add_library(pocketing::pocketing ALIAS pocketing_core)
