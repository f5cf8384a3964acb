// Catch2 main: Kokkos with one thread per test process (CTest runs two processes at once on CI's two cores).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "core/runtime.hpp"

int main(int argc, char** argv) {
  rd::KokkosSession kokkos(1);
  return Catch::Session().run(argc, argv);
}
