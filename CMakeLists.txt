cmake_minimum_required(VERSION 3.25)
project(pocketing VERSION 0.1.0 LANGUAGES CXX)

# One build of everything: core library, API, server, client, benchmarks, tests.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(POCKETING_BUILD_TESTS "Build the tests" ON)
option(POCKETING_BUILD_BENCH "Build the benchmarks" ON)
set(POCKETING_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")
# POCKETING_FUZZ builds tests/fuzz's libFuzzer target (clang only). Use a
# build dir of its own: everything is compiled with ASan, UBSan and libFuzzer's
# coverage instrumentation. Build only the target request_fuzzer there.
option(POCKETING_FUZZ "Build the libFuzzer target request_fuzzer (clang++)" OFF)

# Warnings in our own code (third-party headers come in as SYSTEM). They are
# errors for developers and CI (scripts/test.sh turns POCKETING_WERROR on), not
# in a user's default build, where a newer compiler's new warning must not
# stop the build.
option(POCKETING_WERROR "Treat compiler warnings as errors" OFF)
set(POCKETING_WARNING_FLAGS -Wall -Wextra)
if(POCKETING_WERROR)
  list(APPEND POCKETING_WARNING_FLAGS -Werror)
endif()
add_compile_options(${POCKETING_WARNING_FLAGS})
if(POCKETING_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POCKETING_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(POCKETING_SANITIZE)
    message(FATAL_ERROR "POCKETING_FUZZ brings its own sanitizers: leave POCKETING_SANITIZE empty")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(POCKETING_SANITIZE)
  add_compile_options(-fsanitize=${POCKETING_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${POCKETING_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(absl REQUIRED)

if(POCKETING_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

include(GNUInstallDirs)
add_subdirectory(core)

# Installed package (component `devel`): the library pocketing::pocketing
# and the public headers of include/pocketing/ only, with
# pocketingConfig.cmake and its version file, so a project calls
# find_package(pocketing) and links pocketing::pocketing (docs/api.md).
# `cmake --install <build> --component devel` installs just that; a plain
# `cmake --install` adds pocketd and pocket (component Unspecified).
include(CMakePackageConfigHelpers)
install(TARGETS pocketing_core EXPORT pocketingTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
install(DIRECTORY include/pocketing DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT devel
  FILES_MATCHING PATTERN "*.h")
install(EXPORT pocketingTargets NAMESPACE pocketing::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pocketing COMPONENT devel)
configure_package_config_file(cmake/pocketingConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pocketingConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pocketing)
# 0.x: a minor version may break the API, so only the same minor matches.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pocketingConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pocketingConfig.cmake
  ${PROJECT_BINARY_DIR}/pocketingConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pocketing COMPONENT devel)

add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
# Reference problems shared by the tests and the benchmarks.
add_subdirectory(tests/testing)
add_subdirectory(examples)
if(POCKETING_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(POCKETING_BUILD_TESTS)
  add_subdirectory(tests)
elseif(POCKETING_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
