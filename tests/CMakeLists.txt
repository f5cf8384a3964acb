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
catch_discover_tests(rollerdem_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_LIST rd_tests_default
                     PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
# The physics tests (engines built by tests/helpers.hpp) once more on the Serial space, when the build has a
# parallel default beside it: tests/helpers.hpp's test::engine() reads ROLLERDEM_TEST_SPACE. The deposited bed
# ([bed], some 4 min) runs once: tests/test_determinism.cpp finds Serial bitwise equal to OpenMP on beds like it.
set(ROLLERDEM_PHYSICS_TAGS "[body],[clump],[contact],[energy],[friction],[measure],[neighbor]")
if("SERIAL" IN_LIST ROLLERDEM_BACKENDS AND NOT ROLLERDEM_BACKENDS STREQUAL "SERIAL")
  catch_discover_tests(rollerdem_tests TEST_SPEC "${ROLLERDEM_PHYSICS_TAGS}" TEST_PREFIX "serial: " TEST_LIST rd_tests_serial
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false;ROLLERDEM_TEST_SPACE=serial")
endif()
