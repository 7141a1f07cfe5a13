# Test tiers: label "unit" (fast, default CI suite) and "validation" (long runs, opt-in:
# ctest -L validation). Each subdirectory registers its own tests.
foreach(sub edmd lammps python extremes)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    if(sub MATCHES "^(lammps|extremes)$" AND NOT GRANVIB_WITH_LAMMPS)
      continue()
    endif()
    if(sub STREQUAL "extremes" AND NOT TARGET lmp_granvib)
      continue()    # the plugin build (GRANVIB_LAMMPS_BUILD): no lmp_granvib
    endif()
    add_subdirectory(${sub})
  endif()
endforeach()
