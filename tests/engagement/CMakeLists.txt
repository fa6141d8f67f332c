# Engagement tests (issue 23, label engagement): bench/engagement_sim.py, the
# independent engagement simulator (no code shared with core/), against analytic
# cases within its stated error bound; then the built `pocket generate --plan`
# measured by it (the plain plan). Debian's python3 (python3-numpy, python3-scipy via
# python3-skimage) is /usr/bin/python3; the python3 first on PATH may be another
# interpreter.
find_program(POCKETING_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

add_test(NAME engagement_sim_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/engagement_sim_test.py
    --source-dir ${PROJECT_SOURCE_DIR})
# PYTHONDONTWRITEBYTECODE: importing bench/ leaves no __pycache__ in the source tree.
set_tests_properties(engagement_sim_test PROPERTIES LABELS engagement TIMEOUT 300
  ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

add_test(NAME engagement_plan_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/plan_engagement_test.py
    --pocket $<TARGET_FILE:pocket> --source-dir ${PROJECT_SOURCE_DIR} --mode plan)
# engagement_plan_test takes 32 s here (2 cores shared with other builds). The --mode limit
# run (plans with --max-engagement) is registered once that option exists.
set_tests_properties(engagement_plan_test PROPERTIES LABELS engagement TIMEOUT 1200
  SKIP_RETURN_CODE 77 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
pocketing_test_needs(LABELS engagement TARGETS pocket)
