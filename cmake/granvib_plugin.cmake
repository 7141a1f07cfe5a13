# GRANVIB as a LAMMPS plugin (granvibplugin.so) for a LAMMPS built with the PLUGIN package.
#   -DGRANVIB_LAMMPS_BUILD=<LAMMPS CMake build folder>: its CMakeCache.txt names the source tree
#       (LAMMPS' internal headers), MPI or serial, the integer sizes and the machine suffix.
#   -DGRANVIB_LAMMPS_BUILD=<LAMMPS install prefix> (holding lib*/cmake/LAMMPS/LAMMPSConfig.cmake)
#       together with -DGRANVIB_LAMMPS_SOURCE=<the source tree it was built from>: an install
#       has only the public headers, GRANVIB needs internal ones (neighbor requests, gran/hooke).
# Load it with "plugin load <path>/granvibplugin.so" or put its folder on LAMMPS_PLUGIN_PATH
# (LAMMPS loads every *plugin.so there at start-up).
set(_lb "${GRANVIB_LAMMPS_BUILD}")
set(_lmp_defs "")
set(_lmp_incs "")
if(EXISTS "${_lb}/CMakeCache.txt")
  load_cache("${_lb}" READ_WITH_PREFIX _lmp_ lammps_SOURCE_DIR BUILD_MPI LAMMPS_SIZES
             LAMMPS_MACHINE PKG_PLUGIN PKG_GRANULAR)
  if(NOT _lmp_PKG_PLUGIN OR NOT _lmp_PKG_GRANULAR)
    message(FATAL_ERROR "GRANVIB plugin: LAMMPS in ${_lb} needs the PLUGIN and GRANULAR "
                        "packages (-DPKG_PLUGIN=on -DPKG_GRANULAR=on)")
  endif()
  get_filename_component(_lsrc "${_lmp_lammps_SOURCE_DIR}/../src" ABSOLUTE)
  set(_machine "")
  if(_lmp_LAMMPS_MACHINE)
    set(_machine "_${_lmp_LAMMPS_MACHINE}")
  endif()
  find_library(_lmp_lib NAMES lammps${_machine} PATHS "${_lb}" NO_DEFAULT_PATH REQUIRED)
  set(GRANVIB_LAMMPS_LMP "${_lb}/lmp${_machine}")
  if(NOT _lmp_LAMMPS_SIZES)
    set(_lmp_LAMMPS_SIZES smallbig)
  endif()
  string(TOUPPER "${_lmp_LAMMPS_SIZES}" _sizes)
  list(APPEND _lmp_defs LAMMPS_${_sizes})
  set(_mpi "${_lmp_BUILD_MPI}")
  list(APPEND _lmp_incs "${_lsrc}" "${_lb}/includes")
  add_library(lammps_api INTERFACE)
  target_link_libraries(lammps_api INTERFACE "${_lmp_lib}")
else()
  find_package(LAMMPS CONFIG REQUIRED PATHS "${_lb}" NO_DEFAULT_PATH)
  if(NOT EXISTS "${GRANVIB_LAMMPS_SOURCE}/src/neigh_request.h")
    message(FATAL_ERROR "GRANVIB plugin against the LAMMPS install ${_lb}: set "
                        "-DGRANVIB_LAMMPS_SOURCE to the LAMMPS source tree it was built from")
  endif()
  set(_lsrc "${GRANVIB_LAMMPS_SOURCE}/src")
  set(GRANVIB_LAMMPS_LMP "${_lb}/bin/lmp")
  get_target_property(_ldefs LAMMPS::lammps INTERFACE_COMPILE_DEFINITIONS)
  set(_mpi OFF)
  if(TARGET MPI::MPI_CXX)
    set(_mpi ON)
  endif()
  list(APPEND _lmp_incs "${_lsrc}")
  add_library(lammps_api INTERFACE)
  target_link_libraries(lammps_api INTERFACE LAMMPS::lammps)
endif()
if(_mpi)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(lammps_api INTERFACE MPI::MPI_CXX)
else()
  list(APPEND _lmp_incs "${_lsrc}/STUBS")
endif()
target_include_directories(lammps_api SYSTEM INTERFACE ${_lmp_incs})
target_compile_definitions(lammps_api INTERFACE ${_lmp_defs})
file(STRINGS "${_lsrc}/version.h" _lmpver REGEX "LAMMPS_VERSION ")
message(STATUS "GRANVIB plugin: LAMMPS ${_lb} (${_lmpver}; headers ${_lsrc}; MPI ${_mpi})")

include(${CMAKE_CURRENT_LIST_DIR}/granvib_styles.cmake)

add_library(granvibplugin MODULE ${GRANVIB_STYLE_SOURCES} src/plugin/granvib_plugin.cpp)
target_include_directories(granvibplugin PRIVATE "${_pkg}" "${GRANVIB_GENERATED}")
target_link_libraries(granvibplugin PRIVATE lammps_api granvib_physics granvib_options)
set_target_properties(granvibplugin PROPERTIES PREFIX "" SUFFIX ".so"
                                               LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugin")

# what the LAMMPS tests run: the LAMMPS binary, loading the plugin from LAMMPS_PLUGIN_PATH
set(GRANVIB_TEST_LMP "${GRANVIB_LAMMPS_LMP}")
# LAMMPS loads the plugins on LAMMPS_PLUGIN_PATH at start-up from 2022 on; before, the tests put
# a "plugin load" before each input
file(STRINGS "${_lsrc}/PLUGIN/plugin.cpp" _autoload REGEX "plugin_auto_load")
if(_autoload)
  set(GRANVIB_TEST_ENV "LAMMPS_PLUGIN_PATH=${CMAKE_BINARY_DIR}/plugin")
else()
  set(GRANVIB_TEST_ENV "GRANVIB_LMP_PRELUDE=plugin load ${CMAKE_BINARY_DIR}/plugin/granvibplugin.so")
endif()
if(NOT _mpi)
  list(APPEND GRANVIB_TEST_ENV "GRANVIB_LMP_SERIAL=1")
endif()
