# install_test.cmake (cmake -P): see CMakeLists.txt. Every step is bounded
# (TIMEOUT); both temp dirs are removed on success and on failure.
foreach(var POCKETING_BUILD_DIR POCKETING_CONSUMER_DIR POCKETING_GENERATOR POCKETING_CXX_COMPILER)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_test.cmake: -D${var}=... is required")
  endif()
endforeach()

if(DEFINED ENV{TMPDIR} AND IS_DIRECTORY "$ENV{TMPDIR}")
  set(tmp "$ENV{TMPDIR}")
else()
  set(tmp "/tmp")
endif()
string(RANDOM LENGTH 12 suffix)
set(work "${tmp}/pocketing_install_test_${suffix}")
set(prefix "${work}/prefix")
set(build "${work}/build")

# fail(<message>...): removes the temp dirs and fails the test.
macro(fail)
  file(REMOVE_RECURSE "${work}")
  message(FATAL_ERROR "install_find_package_test: " ${ARGN})
endmacro()

# run(<what> <command>...): runs a command, fails the test when it fails.
macro(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    TIMEOUT 240)
  if(NOT rc EQUAL 0)
    fail("${what} failed (${rc}):\n${out}\n${err}")
  endif()
endmacro()

file(MAKE_DIRECTORY "${work}")
run("cmake --install" ${CMAKE_COMMAND} --install "${POCKETING_BUILD_DIR}" --prefix "${prefix}"
  --component devel)

# Only the public API is installed: no header of core/ or its internal/.
file(GLOB_RECURSE headers RELATIVE "${prefix}/include" "${prefix}/include/*")
if(NOT headers STREQUAL "pocketing/pocketing.h")
  fail("installed headers are '${headers}', expected exactly pocketing/pocketing.h")
endif()

run("configuring the consumer" ${CMAKE_COMMAND} -S "${POCKETING_CONSUMER_DIR}" -B "${build}"
  -G "${POCKETING_GENERATOR}" -DCMAKE_CXX_COMPILER=${POCKETING_CXX_COMPILER}
  -DCMAKE_BUILD_TYPE=${POCKETING_BUILD_TYPE} -DCMAKE_PREFIX_PATH=${prefix})
run("building the consumer" ${CMAKE_COMMAND} --build "${build}")
run("running the consumer" "${build}/pocketing_consumer")

set(expected
  "pocketing 0.1.0 (find_package)\n"
  "level 0 offset 10 loops 1 area 6400.000000\n"
  "level 1 offset 20 loops 1 area 3600.000000\n"
  "level 2 offset 30 loops 1 area 1600.000000\n"
  "level 3 offset 40 loops 1 area 400.000000\n"
  "level 4 offset 50 loops 1 area 0.000001\n"
  "5 levels, grid 45x45\n")
string(CONCAT expected ${expected})
if(NOT out STREQUAL expected)
  fail("the consumer printed\n${out}\nexpected\n${expected}")
endif()
file(REMOVE_RECURSE "${work}")
message(STATUS "install_find_package_test: passed (${work} removed)")
