# pytest suite for the Python side (granvib module and command), run by Debian's python3.
add_test(NAME pytest_python
         COMMAND /usr/bin/python3 -m pytest -q -m "not validation" ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(pytest_python PROPERTIES LABELS "unit;pytest"
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;GRANVIB_BUILD=${CMAKE_BINARY_DIR}")
add_test(NAME pytest_python_validation
         COMMAND sh -c "/usr/bin/python3 -m pytest -q -m validation ${CMAKE_CURRENT_SOURCE_DIR}; rc=$?; [ $rc -eq 5 ] && rc=0; exit $rc")
set_tests_properties(pytest_python_validation PROPERTIES LABELS "validation;pytest"
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;GRANVIB_BUILD=${CMAKE_BINARY_DIR}")
