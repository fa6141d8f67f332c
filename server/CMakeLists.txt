# Server side.
#  pocketing_runner:  the job runner (validation, conversion, admission, the
#                     solver's events); no gRPC server classes, no logging. The
#                     client's embedded mode links it too.
#  pocketing_service: the worker pool, the callback service and the assembled
#                     server (health, reflection, keepalive, limits, drain).
#  pocketd:           the executable.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)

add_library(pocketing_runner STATIC
  convert.cc
  rpc_status.cc
  validation.cc
  job_runner.cc
)
target_link_libraries(pocketing_runner PUBLIC pocketing_core pocketing_proto absl::strings
  absl::str_format absl::status absl::statusor)
set_target_properties(pocketing_runner PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(pocketing_service STATIC
  worker_pool.cc
  pocketing_service.cc
  pocketing_server.cc
  pocketd_flags.cc
)
target_link_libraries(pocketing_service PUBLIC pocketing_runner gRPC::grpc++
  gRPC::grpc++_reflection spdlog::spdlog Threads::Threads)
target_compile_definitions(pocketing_service PRIVATE POCKETING_VERSION="${PROJECT_VERSION}")

add_executable(pocketd server_main.cc)
target_link_libraries(pocketd PRIVATE pocketing_service)
install(TARGETS pocketd RUNTIME DESTINATION bin)
