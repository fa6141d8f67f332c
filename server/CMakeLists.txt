# Server side.
#  pocketing_runner:  the job runner (validation, conversion, admission, the
#                     solver's events); no gRPC server classes, no logging. The
#                     client's embedded mode links it too.
#  pocketing_service: the worker pool, the callback service and the assembled
#                     server (health, reflection, keepalive, limits, drain).
#  pocketd:           the executable.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
# civetweb (MIT; Debian's libcivetweb-dev): the HTTP server of --metrics-listen.
# Found by hand: bookworm's civetweb-config.cmake names /usr/bin/civetweb, which
# the -dev package does not install, and fails.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(pocketing_civetweb INTERFACE)
target_include_directories(pocketing_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(pocketing_civetweb INTERFACE ${CIVETWEB_LIBRARY} ${CMAKE_DL_LIBS})

add_library(pocketing_runner STATIC
  convert.cc
  rpc_status.cc
  validation.cc
  job_runner.cc
)
target_link_libraries(pocketing_runner PUBLIC pocketing_core pocketing_proto absl::strings
  absl::str_format absl::status absl::statusor)
set_target_properties(pocketing_runner PROPERTIES POSITION_INDEPENDENT_CODE ON)

# pocketing_auth: the token file, token lookup and per-client job counts (no
# gRPC), unit-tested and fuzzed on its own.
add_library(pocketing_auth STATIC client_auth.cc)
target_link_libraries(pocketing_auth PUBLIC absl::strings absl::status absl::statusor)
target_include_directories(pocketing_auth PUBLIC ${PROJECT_SOURCE_DIR})

add_library(pocketing_service STATIC
  worker_pool.cc
  pocketing_service.cc
  pocketing_server.cc
  pocketd_flags.cc
  metrics_http.cc
  auth_services.cc
  log_format.cc
)
target_link_libraries(pocketing_service PUBLIC pocketing_runner pocketing_auth gRPC::grpc++
  gRPC::grpc++_reflection spdlog::spdlog pocketing_civetweb Threads::Threads)
target_compile_definitions(pocketing_service PRIVATE POCKETING_VERSION="${PROJECT_VERSION}")

add_executable(pocketd server_main.cc)
target_link_libraries(pocketd PRIVATE pocketing_service)
install(TARGETS pocketd RUNTIME DESTINATION bin)
