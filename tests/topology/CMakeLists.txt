# topology_geos_test: issue 22 checked independently with shapely (GEOS).
# Random star pockets with islands, spikes, necks, arcs, the three-islands
# circle and the round-island lattice run through the built `pocket
# generate` (embedded) at several grids: every level's loop count against
# GEOS's P.buffer(-L) where that count is stable, no topology flag, every
# point on the exact offset to 1e-9; and with --plan --clear-residuals the
# swept tool discs against the pocket (random_pockets_test.py says what is
# checked). Debian's python3 (python3-shapely, python3-numpy) is
# /usr/bin/python3; the python3 first on PATH may be another interpreter.
find_program(POCKETING_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME topology_geos_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/random_pockets_test.py
    --pocket $<TARGET_FILE:pocket>)
set_tests_properties(topology_geos_test PROPERTIES LABELS client TIMEOUT 300)
pocketing_test_needs(LABELS client TARGETS pocket)
