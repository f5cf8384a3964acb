cmake_minimum_required(VERSION 3.16)
project(rollerdem VERSION 0.1.0 LANGUAGES C CXX)
# C is enabled because Debian's FindHDF5 needs it.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROLLERDEM_KERNELS_ONLY "Build only the kernels library (device compile check: no scene parser, I/O or tests)" OFF)
option(ROLLERDEM_TESTS "Build the tests" ON)
option(ROLLERDEM_PYTHON "Build the Python module (import rollerdem; needs Debian's pybind11-dev and python3-dev)" ON)
option(ROLLERDEM_DISCOVER_TESTS "Register each test case with CTest by running the test binary (off for a device build on a machine without the device)" ON)

find_package(Kokkos REQUIRED)
if(Kokkos_VERSION VERSION_LESS 3.4)
  message(FATAL_ERROR "rollerdem needs Kokkos >= 3.4 (found ${Kokkos_VERSION} at ${Kokkos_DIR})")
endif()
set(_rd_has_parallel OFF)
foreach(_dev OPENMP CUDA HIP)
  kokkos_check(DEVICES ${_dev} RETURN_VALUE _has)
  if(_has)
    set(_rd_has_parallel ON)
    list(APPEND ROLLERDEM_BACKENDS ${_dev})
  endif()
endforeach()
kokkos_check(DEVICES SERIAL RETURN_VALUE _has_serial)
if(_has_serial)
  list(APPEND ROLLERDEM_BACKENDS SERIAL)
endif()
if(NOT _rd_has_parallel)
  message(FATAL_ERROR "The Kokkos at ${Kokkos_DIR} has no OpenMP, CUDA or HIP backend (Debian's Serial-only binary is not "
                      "suitable): run scripts/setup.sh, which builds one, or pass -DKokkos_ROOT=<a Kokkos with OpenMP/CUDA/HIP>.")
endif()

# The Python module links the same static libraries into a shared object: everything is position-independent
# (on x86-64 as fast as Debian's default PIE; -fno-semantic-interposition keeps calls inside a library direct).
if(ROLLERDEM_PYTHON AND NOT ROLLERDEM_KERNELS_ONLY)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-semantic-interposition>)
  endif()
endif()

include(cmake/RollerdemWarnings.cmake)
include(kernels/menu/menu.cmake)

# ---- kernels: everything that runs on a device, one object per (menu entry x dimension) -----------------
rollerdem_generate_menu(ROLLERDEM_GENERATED_SOURCES)
# Per-pair data (tangential and rolling springs, per-pair results and losses) in float; the contact law and
# every sum stay double, and so do positions and velocities. Its cost in error: perf/README.md.
set(ROLLERDEM_PAIR_PRECISION "double" CACHE STRING "precision of the per-pair data: double or float")
set_property(CACHE ROLLERDEM_PAIR_PRECISION PROPERTY STRINGS double float)
if(NOT ROLLERDEM_PAIR_PRECISION MATCHES "^(double|float)$")
  message(FATAL_ERROR "ROLLERDEM_PAIR_PRECISION is '${ROLLERDEM_PAIR_PRECISION}': use double or float")
endif()
add_library(rollerdem_kernels STATIC ${ROLLERDEM_GENERATED_SOURCES} kernels/menu/factory.cpp kernels/engine.cpp kernels/generation.cpp)
if(ROLLERDEM_PAIR_PRECISION STREQUAL "float")
  target_compile_definitions(rollerdem_kernels PUBLIC ROLLERDEM_PAIR_FLOAT=1)
endif()
target_include_directories(rollerdem_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(rollerdem_kernels PUBLIC Kokkos::kokkos)
rollerdem_warnings(rollerdem_kernels)
if(NOT "CUDA" IN_LIST ROLLERDEM_BACKENDS AND NOT "HIP" IN_LIST ROLLERDEM_BACKENDS)
  # sqrt without the errno branch (results unchanged: IEEE sqrt either way); device compilers have their own flags
  target_compile_options(rollerdem_kernels PRIVATE -fno-math-errno)
endif()
add_library(rollerdem::kernels ALIAS rollerdem_kernels)

string(REPLACE ";" " " _rd_backends "${ROLLERDEM_BACKENDS}")
message(STATUS "rollerdem ${PROJECT_VERSION}: Kokkos ${Kokkos_VERSION} (${Kokkos_DIR}), backends: ${_rd_backends}")

if(ROLLERDEM_KERNELS_ONLY)
  return()
endif()

# ---- host side: scene model, orchestration, I/O -------------------------------------------------------
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

find_package(Git QUIET)
set(ROLLERDEM_GIT_REVISION "unknown")
if(GIT_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short HEAD WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                  OUTPUT_VARIABLE ROLLERDEM_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
# a float-pair build is another build: its saved states and sweep cases are not mixed with a double one's
if(ROLLERDEM_PAIR_PRECISION STREQUAL "float")
  string(APPEND ROLLERDEM_GIT_REVISION "+pair-float")
endif()
configure_file(core/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/rollerdem_version.hpp @ONLY)

file(GLOB ROLLERDEM_CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp core/io/*.cpp)
add_library(rollerdem_core STATIC ${ROLLERDEM_CORE_SOURCES})
target_include_directories(rollerdem_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(rollerdem_core SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(rollerdem_core PUBLIC rollerdem_kernels ${HDF5_C_LIBRARIES} toml11::toml11 fmt::fmt)
rollerdem_warnings(rollerdem_core)

add_subdirectory(apps)
add_subdirectory(perf)
if(ROLLERDEM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
