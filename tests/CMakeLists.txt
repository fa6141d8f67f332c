# Tests: one directory per layer. Each adds its own gtest executables.
#
# Every test is declared with its labels through the two helpers below, which
# also record, per label, the targets its tests need built. After the layers,
# one custom target per label, `tests_<label>` (tests_core, tests_server,
# ...), builds exactly those targets: CI stages build the labels they run
# (scripts/test.sh), so no stage keeps a list of test targets by hand.

# pocketing_test_needs(LABELS <label>... TARGETS <target>...) records that the
# tests carrying any of LABELS need TARGETS built. The directory's own LABELS
# property (which ctest adds to every test below it) counts as well.
function(pocketing_test_needs)
  cmake_parse_arguments(arg "" "" "LABELS;TARGETS" ${ARGN})
  get_directory_property(dir_labels LABELS)
  foreach(label IN LISTS arg_LABELS dir_labels)
    set_property(GLOBAL APPEND PROPERTY POCKETING_TEST_LABELS ${label})
    set_property(GLOBAL APPEND PROPERTY POCKETING_TEST_TARGETS_${label} ${arg_TARGETS})
  endforeach()
endfunction()

# pocketing_gtest(<target> LABELS <label>... [TIMEOUT <s>]) registers a gtest
# executable's tests (gtest_discover_tests) with every one of LABELS. The
# labels are set by a ctest include file after discovery, so a list works
# (gtest_discover_tests' PROPERTIES cannot pass one) and the placeholder
# <target>_NOT_BUILT of an executable that was not built carries them too:
# `ctest -L <label>` then reports it (Not Run) instead of skipping it.
function(pocketing_gtest target)
  cmake_parse_arguments(arg "" "TIMEOUT" "LABELS" ${ARGN})
  set(properties)
  if(arg_TIMEOUT)
    set(properties PROPERTIES TIMEOUT ${arg_TIMEOUT})
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_LIST ${target}_TESTS ${properties})
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
  file(WRITE "${script}"
    "if(DEFINED ${target}_TESTS)\n"
    "  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${arg_LABELS}\")\n"
    "else()\n"
    "  set_tests_properties(${target}_NOT_BUILT PROPERTIES LABELS \"${arg_LABELS}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  pocketing_test_needs(LABELS ${arg_LABELS} TARGETS ${target})
endfunction()

add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(security)
add_subdirectory(client)
add_subdirectory(drawings)
add_subdirectory(topology)
add_subdirectory(integration)
add_subdirectory(frontend)
add_subdirectory(engagement)
add_subdirectory(reliability)
add_subdirectory(load)
add_subdirectory(deploy)
add_subdirectory(fuzz)
add_subdirectory(sanitizers)
add_subdirectory(install)

# clang_format_check (label format): every C++ file git tracks under core/,
# server/, client/, tests/, bench/ and include/ is clang-formatted
# (scripts/check-format.sh; skipped without clang-format or git).
add_test(NAME clang_format_check
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(clang_format_check PROPERTIES LABELS format TIMEOUT 120 SKIP_RETURN_CODE 77)

# tests_<label>: builds every target the tests labelled <label> need.
get_property(pocketing_test_labels GLOBAL PROPERTY POCKETING_TEST_LABELS)
list(REMOVE_DUPLICATES pocketing_test_labels)
foreach(label IN LISTS pocketing_test_labels)
  get_property(targets GLOBAL PROPERTY POCKETING_TEST_TARGETS_${label})
  list(REMOVE_DUPLICATES targets)
  add_custom_target(tests_${label})
  if(targets)
    add_dependencies(tests_${label} ${targets})
  endif()
endforeach()
