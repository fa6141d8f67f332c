# deploy_manifests_test: docker/Dockerfile, docker/compose.yaml and docker/k8s/
# against the real pocketd and pocket (flags, health services, the compose
# example job). Debian's python3 (with python3-yaml) is /usr/bin/python3; the
# python3 first on PATH may be another interpreter.
find_program(POCKETING_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME deploy_manifests_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/manifests_test.py
    --pocketd $<TARGET_FILE:pocketd> --pocket $<TARGET_FILE:pocket>
    --source-dir ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_manifests_test PROPERTIES LABELS deploy TIMEOUT 300)
pocketing_test_needs(LABELS deploy TARGETS pocketd pocket)
