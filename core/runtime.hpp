// Kokkos start-up and shut-down for programs and tests (RAII).
#pragma once
#include "backends/compat.hpp"

namespace rd {

struct KokkosSession {
  explicit KokkosSession(int threads) { compat::initialize(threads); }
  ~KokkosSession() { Kokkos::finalize(); }
  KokkosSession(const KokkosSession&) = delete;
  KokkosSession& operator=(const KokkosSession&) = delete;
};

}  // namespace rd
