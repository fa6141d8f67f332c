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

# pocket starts as a process per job when a frontend shells out, so it links
# its third-party libraries (gRPC, protobuf, Abseil, libxml2, OpenSSL, ...)
# and libstdc++ statically, as a position-dependent executable: the dynamic
# loader then maps 4 objects instead of 61 and has almost nothing to
# relocate (docs/performance.md, "Small jobs": `pocket generate` on a
# 10 x 10 square 60-93 ms -> 20-22 ms wall on a loaded machine). It takes
# the archives pkg-config lists for grpc++, protobuf and libxml-2.0; when
# one is missing, when a library pocket links has another third-party
# dependency, or in a sanitizer or fuzzing build, pocket links as the other
# programs do.
option(POCKETING_STATIC_POCKET "Link pocket's third-party libraries statically" ON)
set(pocket_static OFF)
if(POCKETING_STATIC_POCKET AND NOT POCKETING_SANITIZE AND NOT POCKETING_FUZZ)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(POCKET_DEPS QUIET grpc++ protobuf libxml-2.0)
  endif()
  if(POCKET_DEPS_FOUND)
    set(pocket_static ON)
    # Our archives under pocketing_cli, in link order; any other dependency
    # must be one the pkg-config list covers.
    set(pocket_archives "")
    set(pocket_todo pocketing_cli)
    set(pocket_known "^(gRPC::grpc\\+\\+|gRPC::grpc|gRPC::gpr|protobuf::libprotobuf|absl::.*|LibXml2::LibXml2|Boost::headers|Threads::Threads|.*/lib(protobuf|grpc\\+\\+|grpc|gpr|upb|xml2|ssl|crypto|z|cares|re2|address_sorting)\\.so[.0-9]*)$")
    foreach(step RANGE 200)  # bounded: a few dozen targets at most
      list(LENGTH pocket_todo pocket_left)
      if(pocket_left EQUAL 0)
        break()
      endif()
      list(POP_FRONT pocket_todo dep)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" dep "${dep}")
      if(dep MATCHES "^pocketing_" AND TARGET ${dep})
        list(REMOVE_ITEM pocket_archives ${dep})
        list(APPEND pocket_archives ${dep})
        get_target_property(dep_libs ${dep} LINK_LIBRARIES)
        if(dep_libs)
          list(APPEND pocket_todo ${dep_libs})
        endif()
      elseif(NOT dep MATCHES "${pocket_known}")
        message(STATUS "pocket links dynamically: ${dep} is not in the static link list")
        set(pocket_static OFF)
      endif()
    endforeach()
    set(pocket_static_libs "")
    foreach(lib ${POCKET_DEPS_STATIC_LIBRARIES})
      if(lib MATCHES "^(m|dl|rt|pthread|c)$")
        continue()  # the C library's parts stay shared
      endif()
      find_library(pocket_static_${lib} NAMES lib${lib}.a)
      if(NOT pocket_static_${lib})
        # The compiler's own (libatomic.a).
        execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${lib}.a
                        OUTPUT_VARIABLE found OUTPUT_STRIP_TRAILING_WHITESPACE)
        if(IS_ABSOLUTE "${found}" AND EXISTS "${found}")
          set(pocket_static_${lib} "${found}" CACHE FILEPATH "" FORCE)
        endif()
      endif()
      if(NOT pocket_static_${lib})
        message(STATUS "pocket links dynamically: no static lib${lib}.a")
        set(pocket_static OFF)
      endif()
      list(APPEND pocket_static_libs ${pocket_static_${lib}})
    endforeach()
  endif()
endif()
if(pocket_static)
  # pocket_main.cc compiles with pocketing_cli's include paths and flags;
  # the link takes our archives and the static third-party ones only.
  target_include_directories(pocket PRIVATE
    $<TARGET_PROPERTY:pocketing_cli,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(pocket PRIVATE
    $<TARGET_PROPERTY:pocketing_cli,INTERFACE_COMPILE_DEFINITIONS>)
  set(pocket_archive_files "")
  foreach(dep ${pocket_archives})
    list(APPEND pocket_archive_files $<TARGET_FILE:${dep}>)
  endforeach()
  add_dependencies(pocket ${pocket_archives})
  set_property(TARGET pocket APPEND PROPERTY LINK_DEPENDS ${pocket_archive_files})
  set_target_properties(pocket PROPERTIES POSITION_INDEPENDENT_CODE OFF)
  target_link_options(pocket PRIVATE -no-pie -static-libstdc++ -static-libgcc)
  target_link_libraries(pocket PRIVATE -Wl,--start-group ${pocket_archive_files}
    ${pocket_static_libs} -Wl,--end-group ${CMAKE_DL_LIBS} m rt Threads::Threads)
  message(STATUS "pocket links its third-party libraries statically")
else()
  target_link_libraries(pocket PRIVATE pocketing_cli)
endif()
install(TARGETS pocket RUNTIME DESTINATION bin)
