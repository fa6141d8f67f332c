# pocketing_proto: the generated pocketing.v1 messages and service, plus the
# google.rpc error details and grpc.health.v1 stubs the server and client use.
find_package(Protobuf REQUIRED MODULE)
find_package(gRPC CONFIG REQUIRED)

# Where Debian keeps the third-party protos (see scripts/install-deps.sh).
find_path(POCKETING_GOOGLEAPIS_DIR google/rpc/error_details.proto
  PATHS /usr/share/gocode/src/github.com/gogo/googleapis REQUIRED NO_DEFAULT_PATH)
find_path(POCKETING_GRPC_PROTO_DIR grpc/health/v1/health.proto
  PATHS /usr/share/grpc-proto REQUIRED NO_DEFAULT_PATH)
get_target_property(POCKETING_GRPC_PLUGIN gRPC::grpc_cpp_plugin LOCATION)

set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})

# pocketing_generate(<root> <relative .proto> <with grpc>) appends the generated
# sources to GENERATED_SRCS.
function(pocketing_generate root rel with_grpc)
  get_filename_component(stem ${rel} NAME_WE)
  get_filename_component(dir ${rel} DIRECTORY)
  set(outs ${GEN_DIR}/${dir}/${stem}.pb.cc ${GEN_DIR}/${dir}/${stem}.pb.h)
  set(args --cpp_out=${GEN_DIR})
  if(with_grpc)
    list(APPEND outs ${GEN_DIR}/${dir}/${stem}.grpc.pb.cc ${GEN_DIR}/${dir}/${stem}.grpc.pb.h)
    list(APPEND args --grpc_out=${GEN_DIR} --plugin=protoc-gen-grpc=${POCKETING_GRPC_PLUGIN})
  endif()
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${Protobuf_PROTOC_EXECUTABLE} ${args} -I ${root} ${root}/${rel}
    DEPENDS ${root}/${rel} ${Protobuf_PROTOC_EXECUTABLE}
    COMMENT "protoc ${rel}")
  set(GENERATED_SRCS ${GENERATED_SRCS} ${outs} PARENT_SCOPE)
endfunction()

set(GENERATED_SRCS)
pocketing_generate(${CMAKE_CURRENT_SOURCE_DIR} pocketing/v1/pocketing.proto TRUE)
pocketing_generate(${POCKETING_GOOGLEAPIS_DIR} google/rpc/status.proto FALSE)
pocketing_generate(${POCKETING_GOOGLEAPIS_DIR} google/rpc/error_details.proto FALSE)
pocketing_generate(${POCKETING_GRPC_PROTO_DIR} grpc/health/v1/health.proto TRUE)

add_library(pocketing_proto STATIC ${GENERATED_SRCS})
# Generated code is not ours: no -Werror on it.
target_compile_options(pocketing_proto PRIVATE -w)
target_include_directories(pocketing_proto SYSTEM PUBLIC ${GEN_DIR} ${Protobuf_INCLUDE_DIRS})
target_link_libraries(pocketing_proto PUBLIC gRPC::grpc++ ${Protobuf_LIBRARIES})
set_target_properties(pocketing_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
