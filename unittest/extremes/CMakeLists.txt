# GRANVIB extremes, faults, bad input, fuzz. Labels: "unit" (bad input, < 60 s),
# "validation" (physics at the extremes, faults), "fuzz" (bounded libFuzzer run, also validation).
set(_py /usr/bin/python3)
if(NOT EXISTS ${_py})
  set(_py ${Python3_EXECUTABLE})
endif()
set(_env "GRANVIB_ROOT=${PROJECT_SOURCE_DIR}" "GRANVIB_BUILD=${CMAKE_BINARY_DIR}"
         "GRANVIB_EDMD_BIN=$<TARGET_FILE:granvib-edmd>" "PYTHONDONTWRITEBYTECODE=1")
if(TARGET lmp_granvib)
  list(APPEND _env "GRANVIB_LMP=$<TARGET_FILE:lmp_granvib>")
endif()

function(granvib_extremes_pytest name file labels timeout)
  add_test(NAME extremes.${name}
           COMMAND ${_py} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/${file}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(extremes.${name} PROPERTIES ENVIRONMENT "${_env}" LABELS "${labels}"
                                                   TIMEOUT ${timeout})
endfunction()

granvib_extremes_pytest(bad_input test_bad_input.py "unit" 300)
granvib_extremes_pytest(generated_input test_generated_input.py "unit" 60)
granvib_extremes_pytest(faults test_faults.py "validation" 900)
granvib_extremes_pytest(physics test_extremes.py "validation" 3600)
granvib_extremes_pytest(sweep test_extremes_sweep.py "validation" 3600)

# hard-engine extremes in process (energy over 1e7 events, long-run invariants, equilibrium gas)
add_executable(granvib_extremes_hard test_extremes_hard.cpp)
target_link_libraries(granvib_extremes_hard PRIVATE granvib_edmd_core granvib_options
                                                    GTest::gtest_main)
gtest_discover_tests(granvib_extremes_hard TEST_PREFIX "extremes." PROPERTIES
                     LABELS "validation" TIMEOUT 3600 DISCOVERY_TIMEOUT 60)

# libFuzzer on the scene parser: own build folder (clang), bounded time (tools/fuzz.sh)
add_test(NAME extremes.fuzz_scene_parser
         COMMAND ${PROJECT_SOURCE_DIR}/tools/fuzz.sh)
set_tests_properties(extremes.fuzz_scene_parser PROPERTIES LABELS "fuzz;validation"
                     ENVIRONMENT "GRANVIB_FUZZ_TIME=60" TIMEOUT 1200)
