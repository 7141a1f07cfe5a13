# GRANVIB event-driven hard-sphere engine
find_path(GRANVIB_TOML11_INCLUDE toml.hpp REQUIRED)

add_library(granvib_edmd_core STATIC engine.cpp calendar.cpp cell_grid.cpp checkpoint.cpp collide.cpp
                                     output.cpp predict.cpp records.cpp scene.cpp slide.cpp tally.cpp)
target_include_directories(granvib_edmd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${GRANVIB_TOML11_INCLUDE})
target_link_libraries(granvib_edmd_core PUBLIC granvib_physics PRIVATE granvib_options)
target_compile_features(granvib_edmd_core PUBLIC cxx_std_17)
if(GRANVIB_NATIVE)    # opt-in (top-level option): AVX/FMA of this machine, not portable
  target_compile_options(granvib_edmd_core PRIVATE -march=native)
endif()

add_executable(granvib-edmd main.cpp)
target_link_libraries(granvib-edmd PRIVATE granvib_edmd_core granvib_options)
set_target_properties(granvib-edmd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
