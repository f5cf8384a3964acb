// Catch2 main: Kokkos with one thread per test process (CTest runs two processes at once on CI's two cores).
// A build whose default space is a GPU (CUDA, HIP) cannot start Kokkos without one: its tests are compiled in CI
// (scripts/setup.sh, phase cuda-kernels) and run only where a GPU is present.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdio>

#include "core/runtime.hpp"
#include "kernels/engine.hpp"

int main(int argc, char** argv) {
#if defined(KOKKOS_ENABLE_CUDA) || defined(KOKKOS_ENABLE_HIP)
  if (rd::device_count() == 0) {
    std::fprintf(stderr, "rollerdem_tests: this build runs on a GPU and none is present: no test run\n");
    return 0;
  }
#endif
  rd::KokkosSession kokkos(1);
  return Catch::Session().run(argc, argv);
}
