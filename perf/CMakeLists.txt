# Benchmarks: performance targets live here, never in timed unit tests. Figures go to perf/README.md.
add_executable(rollerdem_bench_neighbor bench_neighbor.cpp)
target_link_libraries(rollerdem_bench_neighbor PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem_bench_neighbor)

add_executable(rollerdem_bench bench.cpp)
target_link_libraries(rollerdem_bench PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem_bench)
target_compile_definitions(rollerdem_bench PRIVATE ROLLERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
