# Client unit tests: every reader and writer of pocketing_client_io, the
# client library (against a scripted in-process service on 127.0.0.1:0) and
# the pocket command line.
find_library(POCKETING_DIME_LIBRARY dime)
find_path(POCKETING_DIME_INCLUDE dime/Model.h)

find_program(POCKETING_XMLLINT xmllint)
find_program(POCKETING_RSVG_CONVERT rsvg-convert)

function(pocketing_client_test name)
  add_executable(${name} ${name}.cc ${ARGN})
  target_link_libraries(${name} PRIVATE pocketing_client_io GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    POCKETING_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    POCKETING_XMLLINT="${POCKETING_XMLLINT}"
    POCKETING_RSVG_CONVERT="${POCKETING_RSVG_CONVERT}")
  pocketing_gtest(${name} LABELS client)
endfunction()

pocketing_client_test(curves_test)
pocketing_client_test(loop_assembly_test)
pocketing_client_test(json_input_test)
pocketing_client_test(dxf_input_test)
pocketing_client_test(svg_input_test)
pocketing_client_test(svg_output_test)
pocketing_client_test(gcode_output_test)
# Both also write real machining plans, made by the job runner in process.
target_link_libraries(svg_output_test PRIVATE pocketing_runner)
target_link_libraries(gcode_output_test PRIVATE pocketing_runner)
pocketing_client_test(jsonl_output_test)
pocketing_client_test(examples_test)
pocketing_client_test(pocket_cli_test)
target_link_libraries(pocket_cli_test PRIVATE pocketing_cli)
pocketing_client_test(pocketing_client_test)
target_link_libraries(pocketing_client_test PRIVATE pocketing_embedded)

# libdime (BSD) is used only here, as an independent reader to cross-check
# our DXF reader on the bundled example (see client/dxf_input.h for why the
# client does not use it).
if(POCKETING_DIME_LIBRARY AND POCKETING_DIME_INCLUDE)
  target_include_directories(dxf_input_test SYSTEM PRIVATE ${POCKETING_DIME_INCLUDE})
  target_link_libraries(dxf_input_test PRIVATE ${POCKETING_DIME_LIBRARY})
  target_compile_definitions(dxf_input_test PRIVATE POCKETING_HAVE_DIME=1)
endif()
