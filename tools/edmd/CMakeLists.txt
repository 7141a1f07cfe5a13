# GRANVIB event-driven hard-sphere engine
find_path(GRANVIB_TOML11_INCLUDE toml.hpp REQUIRED)

# The scene keys: generated from the one schema the granvib command also reads
set(GRANVIB_SCENE_SCHEMA ${PROJECT_SOURCE_DIR}/python/granvib/scene_schema.toml)
set(_schema_h ${CMAKE_CURRENT_BINARY_DIR}/generated/scene_schema.h)
add_custom_command(OUTPUT ${_schema_h}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/gen_scene_schema.py
          ${GRANVIB_SCENE_SCHEMA} ${_schema_h}
  DEPENDS ${GRANVIB_SCENE_SCHEMA} ${PROJECT_SOURCE_DIR}/tools/gen_scene_schema.py
  COMMENT "Generating scene_schema.h from scene_schema.toml" VERBATIM)
add_custom_target(granvib_scene_schema DEPENDS ${_schema_h})

add_library(granvib_edmd_core STATIC engine.cpp calendar.cpp calendar_prefetch.cpp cell_grid.cpp checkpoint.cpp collide.cpp initial.cpp
                                     output.cpp base_sawtooth.cpp base_sine.cpp predict.cpp records.cpp scene.cpp slide.cpp snapshot.cpp tail.cpp tally.cpp
                                     ${_schema_h})
add_dependencies(granvib_edmd_core granvib_scene_schema)
target_include_directories(granvib_edmd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${CMAKE_CURRENT_BINARY_DIR}/generated
                                                    ${GRANVIB_TOML11_INCLUDE})
target_link_libraries(granvib_edmd_core PUBLIC granvib_physics PRIVATE granvib_options)
target_compile_features(granvib_edmd_core PUBLIC cxx_std_17)
if(GRANVIB_NATIVE)    # opt-in (top-level option): AVX/FMA of this machine, not portable
  target_compile_options(granvib_edmd_core PRIVATE -march=native)
endif()

add_executable(granvib-edmd main.cpp)
target_link_libraries(granvib-edmd PRIVATE granvib_edmd_core granvib_options)
set_target_properties(granvib-edmd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# the compiled scene schema and a scene's derived values as JSON (the soft engine asks it for
# the averaging window; unittest/python/test_schema_agreement.py compares it with the schema)
add_executable(granvib-scene scene_main.cpp)
target_link_libraries(granvib-scene PRIVATE granvib_edmd_core granvib_options)
set_target_properties(granvib-scene PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
