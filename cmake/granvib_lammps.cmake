# GRANVIB as a LAMMPS package built against Debian's liblammps (no PLUGIN package there):
#   libgranvib.so  every style in src/GRANVIB, plus granvib_register() (C linkage)
#   lmp_granvib    Debian's LAMMPS with the GRANVIB styles registered at start-up
# Internal LAMMPS headers come from the unpacked Debian source package (tools/setup.sh).
# With -DGRANVIB_LAMMPS_BUILD=<a LAMMPS CMake build folder> the plugin is built instead
# (cmake/granvib_plugin.cmake).
if(GRANVIB_LAMMPS_BUILD)
  include(${CMAKE_CURRENT_LIST_DIR}/granvib_plugin.cmake)
  return()
endif()
find_package(MPI REQUIRED COMPONENTS CXX)
find_library(LAMMPS_LIBRARY NAMES lammps REQUIRED)
if(NOT EXISTS "${GRANVIB_LAMMPS_SOURCE}/src/lammps.h")
  message(FATAL_ERROR "LAMMPS source tree not found at ${GRANVIB_LAMMPS_SOURCE}; "
                      "run tools/setup.sh ${CMAKE_BINARY_DIR} first (it runs apt-get source lammps)")
endif()
file(STRINGS "${GRANVIB_LAMMPS_SOURCE}/src/version.h" _lmpver REGEX "LAMMPS_VERSION ")
message(STATUS "GRANVIB: LAMMPS headers ${GRANVIB_LAMMPS_SOURCE} (${_lmpver}), library ${LAMMPS_LIBRARY}")

add_library(lammps_api INTERFACE)
target_include_directories(lammps_api SYSTEM INTERFACE "${GRANVIB_LAMMPS_SOURCE}/src")
target_link_libraries(lammps_api INTERFACE ${LAMMPS_LIBRARY} MPI::MPI_CXX)

include(${CMAKE_CURRENT_LIST_DIR}/granvib_styles.cmake)

add_library(granvib SHARED ${GRANVIB_STYLE_SOURCES} src/driver/granvib_register.cpp)
target_include_directories(granvib PUBLIC "${_pkg}" PRIVATE "${GRANVIB_GENERATED}")
target_link_libraries(granvib PUBLIC lammps_api granvib_physics PRIVATE granvib_options)
set_target_properties(granvib PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib"
                                         CXX_VISIBILITY_PRESET default)

add_executable(lmp_granvib src/driver/lmp_granvib.cpp)
target_link_libraries(lmp_granvib PRIVATE granvib granvib_options)
set_target_properties(lmp_granvib PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin"
                                             BUILD_RPATH "${CMAKE_BINARY_DIR}/lib")

# what the LAMMPS tests run
set(GRANVIB_TEST_LMP "$<TARGET_FILE:lmp_granvib>")
set(GRANVIB_TEST_ENV "")
