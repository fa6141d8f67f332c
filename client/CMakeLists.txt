# pocketing_client_io: the client's file formats. Readers (JSON requests, DXF,
# SVG) produce pocketing.v1 messages; writers (SVG picture, G-code, JSON lines)
# consume them. No gRPC calls here: the client library and the `pocket`
# command build on it.
#
# Licences of what is linked: libxml2 (MIT) for SVG's XML, svgpp and Boost
# (Boost Software License, header-only) for SVG's path and transform grammar,
# protobuf (BSD). Nothing GPL. DXF is read by our own group-code reader (see
# dxf_input.h for why not libdime).
find_package(LibXml2 REQUIRED)
find_package(Boost REQUIRED)

add_library(pocketing_client_io STATIC
  drawing.cc
  json_input.cc
  dxf_input.cc
  svg_input.cc
  svg_output.cc
  gcode_output.cc
  jsonl_output.cc
  internal/curves.cc
  internal/loop_assembly.cc
  internal/gcode_reader.cc
)
target_include_directories(pocketing_client_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_client_io
  PUBLIC pocketing_proto absl::status absl::statusor absl::strings absl::str_format
  PRIVATE LibXml2::LibXml2 Boost::headers)
set_target_properties(pocketing_client_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
