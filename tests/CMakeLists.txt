find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of librtw (GoogleTest). Golden vectors live in tests/data, made by scripts in tools/.
function(rtw_add_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rtw::rtw GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RTW_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# Program tests: shell scripts that run the built programs (tests/programs/lib.sh).
function(rtw_add_program_test name)
  add_test(NAME program.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/programs/${name}.sh)
  set_tests_properties(program.${name} PROPERTIES ENVIRONMENT
    "RTW_BIN=${PROJECT_BINARY_DIR}/tools;RTW_SOURCE=${PROJECT_SOURCE_DIR};RTW_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
endfunction()

rtw_add_unit_test(test_io unit/test_stream.cpp unit/test_csv.cpp unit/test_stats.cpp unit/test_cli.cpp)
rtw_add_unit_test(test_stage unit/test_stage.cpp)
rtw_add_unit_test(test_dependencies unit/test_dependencies.cpp)
target_link_libraries(test_dependencies PRIVATE ${RTW_SUNDIALS_TARGETS} ${RTW_NLOPT_TARGET}
                      Ceres::ceres opencv_core)






rtw_add_program_test(convert)
rtw_add_program_test(info)
rtw_add_program_test(compare)
rtw_add_program_test(conventions)
rtw_add_program_test(man_pages)
rtw_add_program_test(install)
set_tests_properties(program.install PROPERTIES LABELS install)
rtw_add_unit_test(test_align unit/test_align.cpp unit/test_align_journey.cpp)
rtw_add_unit_test(test_plot unit/test_plot.cpp)
rtw_add_program_test(plot)
rtw_add_program_test(python_stream)
rtw_add_unit_test(test_dsp unit/test_dsp.cpp)
rtw_add_program_test(align)
rtw_add_program_test(filter)
rtw_add_program_test(resample)
rtw_add_program_test(integrate)
rtw_add_program_test(one_band)
rtw_add_unit_test(test_synth unit/test_synth.cpp)
rtw_add_unit_test(test_synth_sensor unit/test_synth_sensor.cpp)
rtw_add_program_test(synth)
rtw_add_program_test(synth_sensor)
rtw_add_unit_test(test_nn unit/test_nn.cpp)
rtw_add_program_test(nn)
rtw_add_program_test(nn_torch)
set_tests_properties(program.nn_torch PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(program.nn_torch PROPERTIES LABELS slow)
rtw_add_unit_test(test_qcar unit/test_qcar.cpp)
rtw_add_program_test(qcar)
rtw_add_unit_test(test_wiener unit/test_wiener.cpp)
rtw_add_program_test(wiener)
add_executable(test_qcar_fit unit/test_qcar_fit.cpp)
target_link_libraries(test_qcar_fit PRIVATE rtw::rtw GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_qcar_fit DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow)
rtw_add_program_test(study)
set_tests_properties(program.study PROPERTIES LABELS slow TIMEOUT 1500)
rtw_add_program_test(synth_qcar)
rtw_add_program_test(workflow)
set_tests_properties(program.workflow PROPERTIES SKIP_RETURN_CODE 77 LABELS slow)
rtw_add_program_test(workflow_slurm)
set_tests_properties(program.workflow_slurm PROPERTIES SKIP_RETURN_CODE 77 LABELS slow TIMEOUT 600)
rtw_add_program_test(demo)
set_tests_properties(program.demo PROPERTIES LABELS slow TIMEOUT 1500)
