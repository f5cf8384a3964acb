# Benchmarks: performance targets live here, never in timed unit tests. Figures go to perf/README.md.
add_executable(rollerdem_bench_neighbor bench_neighbor.cpp)
target_link_libraries(rollerdem_bench_neighbor PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem_bench_neighbor)

add_executable(rollerdem_bench bench.cpp)
target_link_libraries(rollerdem_bench PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem_bench)
target_compile_definitions(rollerdem_bench PRIVATE ROLLERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# the floor kernel the peer run times beside rollerdem (perf/floor.cpp); Kokkos only, no engine code
add_executable(rollerdem_floor floor.cpp)
target_link_libraries(rollerdem_floor PRIVATE Kokkos::kokkos CLI11::CLI11 fmt::fmt)
target_include_directories(rollerdem_floor PRIVATE ${PROJECT_SOURCE_DIR})
rollerdem_warnings(rollerdem_floor)
