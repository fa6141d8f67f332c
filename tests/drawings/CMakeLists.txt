# drawing_corpus_test: drawings written by other programs (ezdxf at test
# time; a few fixture files) run through the built `pocket generate` and
# checked with shapely (GEOS) against the region ezdxf / the generator give,
# independently of our readers (corpus_test.py says what is checked).
# Debian's python3 (python3-ezdxf, python3-shapely) is /usr/bin/python3; the
# python3 first on PATH may be another interpreter.
find_program(POCKETING_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME drawing_corpus_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/corpus_test.py
    --pocket $<TARGET_FILE:pocket> --source-dir ${PROJECT_SOURCE_DIR})
set_tests_properties(drawing_corpus_test PROPERTIES LABELS client TIMEOUT 180)
pocketing_test_needs(LABELS client TARGETS pocket)
