// Deterministic sums: the result does not depend on the thread count or backend. Values are summed in
// fixed blocks of kBlock indices (in parallel over blocks, in order inside a block), then the block sums are
// added in order on the host. Kokkos' own parallel_reduce combines per-thread partial sums and would change
// the last bits with the number of threads.
#pragma once
#include <vector>

#include "backends/compat.hpp"

namespace rd {

constexpr int kBlock = 1024;

template <class Space> struct BlockSum {
  using Scratch = Kokkos::View<double**, Kokkos::LayoutRight, typename Space::memory_space>;
  Scratch scratch;

  // f(i, double* out) adds index i's K values to out[0..K-1].
  template <int K, class F> std::vector<double> sum(const char* label, long long n, const F& f) {
    const long long nb = (n + kBlock - 1) / kBlock;
    if (static_cast<long long>(scratch.extent(0)) < nb || static_cast<int>(scratch.extent(1)) < K)
      scratch = Scratch("rd::BlockSum", nb > 0 ? nb : 1, K);
    auto s = scratch;
    Kokkos::parallel_for(
        label, Kokkos::RangePolicy<Space>(0, nb), KOKKOS_LAMBDA(const long long b) {
          double acc[K];
          for (int c = 0; c < K; ++c) acc[c] = 0.0;
          const long long end = (b + 1) * kBlock < n ? (b + 1) * kBlock : n;
          for (long long i = b * kBlock; i < end; ++i) f(i, acc);
          for (int c = 0; c < K; ++c) s(b, c) = acc[c];
        });
    auto h = Kokkos::create_mirror_view(s);
    Kokkos::deep_copy(h, s);
    std::vector<double> out(K, 0.0);
    for (long long b = 0; b < nb; ++b)
      for (int c = 0; c < K; ++c) out[c] += h(b, c);
    return out;
  }
};

}  // namespace rd
