cmake_minimum_required(VERSION 3.18)
project(GRANVIB VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANVIB_WITH_LAMMPS "Build the LAMMPS package (libgranvib.so, lmp_granvib)" ON)
option(GRANVIB_WITH_TESTS
       "Register the tests: the LAMMPS ones (pytest) always, the GoogleTest ones if it is found" ON)
option(GRANVIB_WITH_BENCH "Build the benchmarks (with the EDMD engine)" ON)
option(GRANVIB_NATIVE "Build the EDMD engine for this CPU only (-march=native, FMA; not portable)"
       OFF)
set(GRANVIB_SANITIZE "" CACHE STRING "Sanitizers, e.g. address;undefined (empty = off)")
set(GRANVIB_LAMMPS_BUILD "" CACHE PATH
    "A LAMMPS CMake build folder (or install prefix) with PLUGIN and GRANULAR: build the GRANVIB \
plugin granvibplugin.so for it instead of lmp_granvib against Debian's LAMMPS")
set(GRANVIB_LAMMPS_SOURCE "${CMAKE_BINARY_DIR}/lammps-src/tree" CACHE PATH
    "Unpacked Debian LAMMPS source tree (internal headers); tools/setup.sh fetches it")
# The EDMD engine reads its scenes with toml11 (toml.hpp): built when that is found, except in a
# plugin build (GRANVIB_LAMMPS_BUILD), which needs nothing but the LAMMPS build
find_path(GRANVIB_TOML11_INCLUDE toml.hpp)
set(_edmd_default OFF)
if(GRANVIB_TOML11_INCLUDE AND NOT GRANVIB_LAMMPS_BUILD)
  set(_edmd_default ON)
endif()
option(GRANVIB_WITH_EDMD "Build the EDMD engine tools/edmd (needs toml11's toml.hpp)"
       ${_edmd_default})

# Common warnings and sanitizers for every project target
add_library(granvib_options INTERFACE)
target_compile_options(granvib_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                 -Wno-unused-parameter)
if(GRANVIB_SANITIZE)
  string(REPLACE ";" "," _san "${GRANVIB_SANITIZE}")
  target_compile_options(granvib_options INTERFACE -fsanitize=${_san} -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=all)
  target_link_options(granvib_options INTERFACE -fsanitize=${_san})
endif()

# Physics shared by both engines: header only, no LAMMPS
add_library(granvib_physics INTERFACE)
target_include_directories(granvib_physics INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src/GRANVIB)

if(GRANVIB_WITH_EDMD OR GRANVIB_WITH_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
endif()

if(GRANVIB_WITH_TESTS)
  enable_testing()
  find_package(GTest QUIET)
  if(GTest_FOUND)
    include(GoogleTest)
  endif()
endif()

if(GRANVIB_WITH_EDMD AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/edmd/CMakeLists.txt)
  add_subdirectory(tools/edmd)
endif()
if(GRANVIB_WITH_LAMMPS)
  include(cmake/granvib_lammps.cmake)
endif()

if(GRANVIB_WITH_TESTS)
  if(GTest_FOUND AND GRANVIB_WITH_EDMD)
    add_subdirectory(unittest)
  elseif(GRANVIB_WITH_LAMMPS)
    # without GoogleTest or the engine (a plugin build): the LAMMPS tests alone
    set(_gt "not found")
    if(GTest_FOUND)
      set(_gt "found")
    endif()
    message(STATUS "GRANVIB: only the LAMMPS tests (unittest/lammps): GoogleTest ${_gt}, "
                   "EDMD engine ${GRANVIB_WITH_EDMD}")
    add_subdirectory(unittest/lammps)
  endif()
endif()
if(GRANVIB_WITH_BENCH AND GRANVIB_WITH_EDMD AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
