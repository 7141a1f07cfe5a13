# Benchmarks: performance goals live here, never in timed unit tests. Each subfolder adds its own
# targets; `cmake --build build --target bench` builds them all. Results go into the README.
add_custom_target(bench)
foreach(sub edmd lammps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    if(sub STREQUAL "lammps" AND NOT GRANVIB_WITH_LAMMPS)
      continue()
    endif()
    add_subdirectory(${sub})
  endif()
endforeach()
