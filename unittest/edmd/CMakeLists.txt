# GRANVIB EDMD tests. Labels: "unit" (fast), "validation" (long physics runs).
add_executable(granvib_edmd_tests test_collisions.cpp test_predictors.cpp test_scheduler.cpp
                                  test_physics.cpp test_scene.cpp test_checkpoint.cpp
                                  test_calendar.cpp test_slide.cpp test_tail.cpp
                                  test_ride_sine.cpp test_periodic.cpp test_output.cpp
                                  test_initial.cpp test_flags.cpp test_base.cpp
                                  test_snapshot.cpp test_rough.cpp)
# Eigen: the independent (matrix) form of the rough collision rule in test_rough.cpp
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(granvib_edmd_tests PRIVATE granvib_edmd_core granvib_options GTest::gtest_main
                                                 Eigen3::Eigen)
target_compile_definitions(granvib_edmd_tests PRIVATE
                           GRANVIB_CONTRACT="${PROJECT_SOURCE_DIR}/python/granvib/output_contract.toml")
gtest_discover_tests(granvib_edmd_tests TEST_PREFIX "edmd." PROPERTIES LABELS "unit"
                     DISCOVERY_TIMEOUT 60)

add_executable(granvib_edmd_validation test_validation.cpp)
target_link_libraries(granvib_edmd_validation PRIVATE granvib_edmd_core granvib_options
                                                      GTest::gtest_main)
target_compile_definitions(granvib_edmd_validation
                           PRIVATE GRANVIB_SCENES_DIR="${PROJECT_SOURCE_DIR}/examples/scenes")
gtest_discover_tests(granvib_edmd_validation TEST_PREFIX "edmd." PROPERTIES LABELS "validation"
                     TIMEOUT 3600 DISCOVERY_TIMEOUT 60)

add_test(NAME edmd.cli_resume_and_errors
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_resume.py
                 $<TARGET_FILE:granvib-edmd> ${PROJECT_SOURCE_DIR}/examples/scenes/small.toml
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_work
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_restitution.toml)
set_tests_properties(edmd.cli_resume_and_errors PROPERTIES LABELS "unit" TIMEOUT 300)

# the curved pair predictor (sliding, and riding a sine base) against the brute-force search on
# 1e5 random configurations each
add_test(NAME edmd.validation.slide_pairs_1e5
         COMMAND granvib_edmd_tests
                 --gtest_filter=Slide.PairPredictionsAgainstBruteForce:RideSine.PairPredictionsAgainstBruteForce)
set_tests_properties(edmd.validation.slide_pairs_1e5 PROPERTIES LABELS "validation" TIMEOUT 600
                     ENVIRONMENT "GRANVIB_SLIDE_CASES=100000")
