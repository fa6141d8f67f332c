# install_find_package_test (label install): installs this build's package
# (component devel: pocketing::pocketing and include/pocketing/) into a temp
# prefix, configures and builds consumer/ against it with
# find_package(pocketing) in a temp dir, runs it and checks its output (the
# levels of a 100 x 100 square, R = S = 10: squares of side 80, 60, 40, 20
# and, at the peak, 0.001),
# then removes both temp dirs. Not in sanitizer builds: the installed archive
# would need the sanitizer runtime in the consumer's link too.
if(NOT POCKETING_SANITIZE AND NOT POCKETING_FUZZ)
  add_test(NAME install_find_package_test
    COMMAND ${CMAKE_COMMAND}
      -DPOCKETING_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DPOCKETING_CONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DPOCKETING_GENERATOR=${CMAKE_GENERATOR}
      -DPOCKETING_CXX_COMPILER=${CMAKE_CXX_COMPILER}
      -DPOCKETING_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
  set_tests_properties(install_find_package_test PROPERTIES LABELS install TIMEOUT 300)
  pocketing_test_needs(LABELS install TARGETS pocketing_core)
endif()
