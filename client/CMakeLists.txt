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
  PUBLIC pocketing_proto pocketing_core absl::status absl::statusor absl::strings absl::str_format
  PRIVATE pocketing_runner LibXml2::LibXml2 Boost::headers)
set_target_properties(pocketing_client_io PROPERTIES POSITION_INDEPENDENT_CODE ON)

# pocketing_client: the gRPC client of pocketd (deadlines, bounded retries,
# decoded error details, health) over the generated stubs.
find_package(gRPC CONFIG REQUIRED)
add_library(pocketing_client STATIC
  client_status.cc
  pocketing_client.cc
)
target_include_directories(pocketing_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_client PUBLIC pocketing_proto gRPC::grpc++ absl::strings)

# pocketing_embedded: jobs in process through the server's job runner (the
# code a pocketd worker runs; no gRPC server, no network).
add_library(pocketing_embedded STATIC embedded_runner.cc)
target_link_libraries(pocketing_embedded PUBLIC pocketing_client pocketing_runner)

# pocketing_cli and pocket: the command-line client.
add_library(pocketing_cli STATIC pocket_cli.cc)
target_link_libraries(pocketing_cli PUBLIC pocketing_client pocketing_embedded pocketing_client_io
  absl::strings absl::str_format)
add_executable(pocket pocket_main.cc)
target_link_libraries(pocket PRIVATE pocketing_cli)
install(TARGETS pocket RUNTIME DESTINATION bin)
