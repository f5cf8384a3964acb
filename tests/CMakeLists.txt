find_package(Catch2 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)  # (header-only: the bonded cantilever's discrete model)
include(Catch)

# One executable; every TEST_CASE becomes its own CTest test (catch_discover_tests), so `ctest -j2` spreads
# them over both cores. Each process runs Kokkos with one thread (tests/main.cpp) unless a test sets more.
file(GLOB ROLLERDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(rollerdem_tests main.cpp ${ROLLERDEM_TEST_SOURCES})
target_link_libraries(rollerdem_tests PRIVATE rollerdem_apps Catch2::Catch2 Eigen3::Eigen)
target_compile_definitions(rollerdem_tests PRIVATE ROLLERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                   ROLLERDEM_BINARY="$<TARGET_FILE:rollerdem>"
                                                   ROLLERDEM_BENCH="$<TARGET_FILE:rollerdem_bench>")
add_dependencies(rollerdem_tests rollerdem rollerdem_bench rollerdem_fuzz)
rollerdem_warnings(rollerdem_tests)
# the mutation fuzzer of the scene checker and the saved-state reader (scripts/fuzz.sh; tests/test_fuzz.cpp runs it briefly)
add_executable(rollerdem_fuzz fuzz.cpp)
target_link_libraries(rollerdem_fuzz PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem_fuzz)
target_compile_definitions(rollerdem_tests PRIVATE ROLLERDEM_FUZZ="$<TARGET_FILE:rollerdem_fuzz>")
if(NOT ROLLERDEM_DISCOVER_TESTS)  # a device build without its device: compiled, not registered (tests/main.cpp)
  return()
endif()
# -w NoTests: a CTest entry whose name matches no TEST_CASE fails instead of passing with nothing run (a ';' in a
# test's name once split it into two such entries, and the test never ran)
catch_discover_tests(rollerdem_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_LIST rd_tests_default EXTRA_ARGS -w NoTests
                     PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
# The Python module's tests (tests/python, pytest from Debian's python3-pytest), one CTest test per file
if(TARGET _rollerdem)
  add_dependencies(rollerdem_tests _rollerdem)
  file(GLOB ROLLERDEM_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(_py ${ROLLERDEM_PY_TESTS})
    get_filename_component(_name ${_py} NAME_WE)
    add_test(NAME "python.${_name}" COMMAND ${ROLLERDEM_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_py}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties("python.${_name}" PROPERTIES ENVIRONMENT
                         "PYTHONPATH=${ROLLERDEM_PYTHON_DIR};OMP_NUM_THREADS=1;OMP_PROC_BIND=false;ROLLERDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
# The physics tests (engines built by tests/helpers.hpp) once more on the Serial space, when the build has a
# parallel default beside it: tests/helpers.hpp's test::engine() reads ROLLERDEM_TEST_SPACE. The deposited bed
# ([bed], some 4 min) runs once: tests/test_determinism.cpp finds Serial bitwise equal to OpenMP on beds like it.
set(ROLLERDEM_PHYSICS_TAGS "[body],[clump],[contact],[energy],[friction],[measure],[neighbor]")
if("SERIAL" IN_LIST ROLLERDEM_BACKENDS AND NOT ROLLERDEM_BACKENDS STREQUAL "SERIAL")
  catch_discover_tests(rollerdem_tests TEST_SPEC "${ROLLERDEM_PHYSICS_TAGS}" TEST_PREFIX "serial: " TEST_LIST rd_tests_serial
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS -w NoTests
                       PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false;ROLLERDEM_TEST_SPACE=serial")
endif()

# The host side under AddressSanitizer + UndefinedBehaviorSanitizer, for .ci/run (scripts/sanitize.sh): the scene
# parser and checker (core/scene*.cpp, scene_checks.cpp, timestep.cpp), the saved-state file and the run's output
# (core/io/*.cpp, restart.cpp, run_output.cpp, series.cpp), the tests that drive them and the fuzzer, instrumented
# at -O1 -g; everything else (the rest of core, apps and the kernels, whose state_io.hpp checks a saved state's
# contents) is this build's uninstrumented code, linked in for the symbols these objects do not define. Not in
# `all`. Every line instrumented, kernels too: `scripts/sanitize.sh --all` (build-asan/).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND NOT CMAKE_CXX_COMPILER MATCHES "nvcc_wrapper")
  set(_rd_san -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1 -g)
  file(GLOB _rd_san_core CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/scene*.cpp ${PROJECT_SOURCE_DIR}/core/io/*.cpp)
  list(APPEND _rd_san_core ${PROJECT_SOURCE_DIR}/core/timestep.cpp ${PROJECT_SOURCE_DIR}/core/restart.cpp
       ${PROJECT_SOURCE_DIR}/core/run_output.cpp ${PROJECT_SOURCE_DIR}/core/series.cpp)
  add_library(rollerdem_host_san OBJECT EXCLUDE_FROM_ALL ${_rd_san_core})
  target_link_libraries(rollerdem_host_san PUBLIC rollerdem_core)  # its include paths and definitions
  target_compile_options(rollerdem_host_san PRIVATE ${_rd_san})
  add_executable(rollerdem_fuzz_san EXCLUDE_FROM_ALL fuzz.cpp $<TARGET_OBJECTS:rollerdem_host_san>)
  target_link_libraries(rollerdem_fuzz_san PRIVATE rollerdem_core CLI11::CLI11)
  target_compile_options(rollerdem_fuzz_san PRIVATE ${_rd_san})
  target_link_options(rollerdem_fuzz_san PRIVATE -fsanitize=address,undefined)
  add_executable(rollerdem_tests_san EXCLUDE_FROM_ALL main.cpp test_scene.cpp test_explicit.cpp test_hostile.cpp test_h5_writer.cpp
                                                      $<TARGET_OBJECTS:rollerdem_host_san>)
  target_link_libraries(rollerdem_tests_san PRIVATE rollerdem_apps Catch2::Catch2)
  target_compile_options(rollerdem_tests_san PRIVATE ${_rd_san})
  target_link_options(rollerdem_tests_san PRIVATE -fsanitize=address,undefined)
  target_compile_definitions(rollerdem_tests_san PRIVATE ROLLERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                         ROLLERDEM_BINARY="$<TARGET_FILE:rollerdem>"
                                                         ROLLERDEM_BENCH="$<TARGET_FILE:rollerdem_bench>"
                                                         ROLLERDEM_FUZZ="$<TARGET_FILE:rollerdem_fuzz_san>")
  add_dependencies(rollerdem_tests_san rollerdem rollerdem_fuzz_san)
endif()
