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

# Warnings are errors in our own code. Third-party headers come in as SYSTEM.
add_compile_options(-Wall -Wextra -Werror)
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

add_subdirectory(core)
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
endif()
