# Frontend tests (issue 26): the Python client package in client/python against
# the built pocketd on loopback. frontend_harness.py installs the package the way
# a user does (a venv with --system-site-packages, `pip install --no-index
# client/python`: its backend generates the pocketing.v1 stubs from proto/ into
# a temp dir of this build tree), starts pocketd on 127.0.0.1:0, runs one
# unittest file, drains pocketd and removes the temp dir. A missing Debian
# module (python3-pip, python3-shapely, python3-ezdxf, python3-numpy) skips the
# test loudly (exit 77), and so does a missing freecadcmd. Debian's python3 (python3-grpcio, python3-protobuf) is
# /usr/bin/python3; the python3 first on PATH may be another interpreter.
find_program(POCKETING_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

# frontend_python_client_test: streaming order, values against closed forms
# (Fig. 10, an annulus), machining passes, errors with field paths and
# ErrorInfo, cancellation by closing the stream (checked in pocketd's log),
# deadlines, asyncio, version checks. Needs no optional module.
add_test(NAME frontend_python_client_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/frontend_harness.py
    --pocketd $<TARGET_FILE:pocketd> --source-dir ${PROJECT_SOURCE_DIR}
    --work-dir ${CMAKE_CURRENT_BINARY_DIR} --version ${PROJECT_VERSION}
    --suite ${CMAKE_CURRENT_SOURCE_DIR}/test_client.py --require pip --require grpc)
# frontend_python_convert_test: shapely and ezdxf in, shapely and numpy out,
# checked against GEOS distances and buffers and ezdxf's own geometry.
add_test(NAME frontend_python_convert_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/frontend_harness.py
    --pocketd $<TARGET_FILE:pocketd> --source-dir ${PROJECT_SOURCE_DIR}
    --work-dir ${CMAKE_CURRENT_BINARY_DIR} --version ${PROJECT_VERSION}
    --suite ${CMAKE_CURRENT_SOURCE_DIR}/test_convert.py --require pip --require grpc
    --require shapely --require ezdxf --require numpy)
# frontend_freecad_test: pocketing.freecad in headless FreeCAD (freecadcmd,
# Debian's freecad-python3): a face of lines, an arc, a B-spline and a circular
# hole through pocketd and through the embedded `pocket` (the same Path), every
# cutting move inside the face and R from its walls, every G2/G3 an arc (read
# by RS274 and by FreeCAD's PathGeom alike). Skips loudly without freecadcmd.
add_test(NAME frontend_freecad_test
  COMMAND ${POCKETING_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/frontend_harness.py
    --pocketd $<TARGET_FILE:pocketd> --pocket $<TARGET_FILE:pocket> --source-dir ${PROJECT_SOURCE_DIR}
    --work-dir ${CMAKE_CURRENT_BINARY_DIR} --version ${PROJECT_VERSION}
    --suite ${CMAKE_CURRENT_SOURCE_DIR}/test_freecad.py --runner freecadcmd --require pip --require grpc)
set_tests_properties(frontend_python_client_test frontend_python_convert_test frontend_freecad_test
  PROPERTIES LABELS frontend TIMEOUT 300 SKIP_RETURN_CODE 77)
pocketing_test_needs(LABELS frontend TARGETS pocketd pocket)
