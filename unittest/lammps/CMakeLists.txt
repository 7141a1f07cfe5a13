# GRANVIB LAMMPS styles: pytest files run against lmp_granvib, or against a LAMMPS build loading
# the plugin (cmake/granvib_plugin.cmake sets GRANVIB_TEST_LMP / GRANVIB_TEST_ENV).
# Labels: unit = fast, validation = long; "lammps" = the LAMMPS suite (the current-LAMMPS tier).
set(_py /usr/bin/python3)
if(NOT EXISTS ${_py})
  set(_py ${Python3_EXECUTABLE})
endif()
set(_env "GRANVIB_LMP=${GRANVIB_TEST_LMP}" ${GRANVIB_TEST_ENV} "GRANVIB_ROOT=${PROJECT_SOURCE_DIR}"
         "PYTHONDONTWRITEBYTECODE=1")

foreach(t potentials collisions base_motion ledger errors guard_rails numerics groups pair_styles
          rotation tangential contact_models omp sources coding_standard readme)
  add_test(NAME lammps_${t}
           COMMAND ${_py} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(lammps_${t} PROPERTIES ENVIRONMENT "${_env}" LABELS "unit;lammps" TIMEOUT 300)
endforeach()

add_test(NAME lammps_validation
         COMMAND ${_py} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_validation.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(lammps_validation PROPERTIES ENVIRONMENT "${_env}" LABELS "validation"
                                                  TIMEOUT 7200)

# the sources compile against the headers of 29 Sep 2021 and of the current releases (syntax only;
# the current-LAMMPS tier, tools/test_lammps_current.sh, builds and runs them)
if(TARGET lmp_granvib)
  add_test(NAME lammps_api_current
           COMMAND ${PROJECT_SOURCE_DIR}/tools/check_lammps_api.sh ${CMAKE_BINARY_DIR})
  # exit status 77: the current sources were not fetched by tools/setup.sh (skipped, says why)
  set_tests_properties(lammps_api_current PROPERTIES LABELS "unit" TIMEOUT 300
                                                     SKIP_RETURN_CODE 77)
endif()
