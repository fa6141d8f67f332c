# The request fuzzer (issue 8): request_fuzzer.cc is the target.
#  - POCKETING_FUZZ=ON (clang, its own build dir, e.g. build/fuzz): the
#    libFuzzer binary request_fuzzer. scripts/test.sh runs it for 60 s on
#    corpus/ (the committed seeds).
#  - the normal build (POCKETING_BUILD_TESTS): request_fuzz_replay, the same
#    target with a plain main, and one ctest per file of regressions/ (every
#    crash the fuzzer ever found, label fuzz), plus write_seed_corpus, which
#    regenerates corpus/:
#      build/dev/tests/fuzz/write_seed_corpus tests/fuzz/corpus examples/*.json
add_library(pocketing_fuzz_target STATIC request_fuzzer.cc)
target_include_directories(pocketing_fuzz_target PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_fuzz_target PUBLIC pocketing_runner)

if(POCKETING_FUZZ)
  add_executable(request_fuzzer request_fuzzer.cc)
  target_include_directories(request_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(request_fuzzer PRIVATE pocketing_runner)
  target_link_options(request_fuzzer PRIVATE -fsanitize=fuzzer)
endif()

if(POCKETING_BUILD_TESTS)
  add_executable(request_fuzz_replay replay_main.cc)
  target_link_libraries(request_fuzz_replay PRIVATE pocketing_fuzz_target)

  add_executable(write_seed_corpus write_seed_corpus.cc)
  target_link_libraries(write_seed_corpus PRIVATE pocketing_reliability_util)

  # One test per regression file; CONFIGURE_DEPENDS picks up new files.
  file(GLOB POCKETING_FUZZ_REGRESSIONS CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/regressions/*)
  foreach(input ${POCKETING_FUZZ_REGRESSIONS})
    get_filename_component(name ${input} NAME)
    if(name STREQUAL "README.md")
      continue()
    endif()
    add_test(NAME fuzz_regression.${name} COMMAND request_fuzz_replay ${input})
    set_tests_properties(fuzz_regression.${name} PROPERTIES LABELS fuzz TIMEOUT 60)
  endforeach()
  # The whole seed corpus must run clean too (it is what CI's 60 s run
  # starts from).
  add_test(NAME fuzz_seed_corpus COMMAND request_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
  set_tests_properties(fuzz_seed_corpus PROPERTIES LABELS fuzz TIMEOUT 300)
  pocketing_test_needs(LABELS fuzz TARGETS request_fuzz_replay)
endif()

# The drawing readers' fuzzers: dxf_fuzzer.cc (ParseDxf) and svg_fuzzer.cc
# (ParseSvg), with what they share in drawing_fuzz.h. Built the same two ways:
#  - POCKETING_FUZZ=ON: the libFuzzer binaries dxf_fuzzer and svg_fuzzer
#    (scripts/test.sh runs each for 45 s on corpus_dxf/ and corpus_svg/);
#  - the normal build: dxf_fuzz_replay and svg_fuzz_replay, one ctest per file
#    of regressions_dxf/ and regressions_svg/ (label fuzz), and one for each
#    whole seed corpus.
# The seeds are one options byte (see drawing_fuzz.h; 0: the defaults) and a
# drawing: examples/*.dxf, examples/*.svg and small drawings like those of
# tests/drawings/corpus_test.py.
foreach(reader dxf svg)
  add_library(pocketing_${reader}_fuzz_target STATIC ${reader}_fuzzer.cc)
  target_include_directories(pocketing_${reader}_fuzz_target PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(pocketing_${reader}_fuzz_target PUBLIC pocketing_client_io)

  if(POCKETING_FUZZ)
    add_executable(${reader}_fuzzer ${reader}_fuzzer.cc)
    target_include_directories(${reader}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${reader}_fuzzer PRIVATE pocketing_client_io)
    target_link_options(${reader}_fuzzer PRIVATE -fsanitize=fuzzer)
  endif()

  if(POCKETING_BUILD_TESTS)
    add_executable(${reader}_fuzz_replay replay_main.cc)
    target_link_libraries(${reader}_fuzz_replay PRIVATE pocketing_${reader}_fuzz_target)
    file(GLOB regressions CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions_${reader}/*)
    foreach(input ${regressions})
      get_filename_component(name ${input} NAME)
      if(name STREQUAL "README.md")
        continue()
      endif()
      add_test(NAME fuzz_regression_${reader}.${name} COMMAND ${reader}_fuzz_replay ${input})
      set_tests_properties(fuzz_regression_${reader}.${name} PROPERTIES LABELS fuzz TIMEOUT 60)
    endforeach()
    add_test(NAME fuzz_seed_corpus_${reader}
      COMMAND ${reader}_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_${reader})
    set_tests_properties(fuzz_seed_corpus_${reader} PROPERTIES LABELS fuzz TIMEOUT 300)
    pocketing_test_needs(LABELS fuzz TARGETS ${reader}_fuzz_replay)
  endif()
endforeach()

# The token file and bearer parsers (issue 25): token_fuzzer.cc, built the
# same two ways (token_fuzzer with POCKETING_FUZZ=ON; token_fuzz_replay and a
# ctest on the seeds of corpus_tokens/ in the normal build).
add_library(pocketing_token_fuzz_target STATIC token_fuzzer.cc)
target_include_directories(pocketing_token_fuzz_target PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pocketing_token_fuzz_target PUBLIC pocketing_auth)
if(POCKETING_FUZZ)
  add_executable(token_fuzzer token_fuzzer.cc)
  target_include_directories(token_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(token_fuzzer PRIVATE pocketing_auth)
  target_link_options(token_fuzzer PRIVATE -fsanitize=fuzzer)
endif()
if(POCKETING_BUILD_TESTS)
  add_executable(token_fuzz_replay replay_main.cc)
  target_link_libraries(token_fuzz_replay PRIVATE pocketing_token_fuzz_target)
  add_test(NAME fuzz_seed_corpus_tokens
    COMMAND token_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_tokens)
  set_tests_properties(fuzz_seed_corpus_tokens PROPERTIES LABELS "fuzz;security" TIMEOUT 60)
  pocketing_test_needs(LABELS fuzz security TARGETS token_fuzz_replay)
endif()
