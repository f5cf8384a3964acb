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
  long long round_trips = 0, bytes = 0;  // the block sums copied to the host (HostTraffic)

  // f(i, double* out) adds index i's K values to out[0..K-1].
  template <int K, class F> std::vector<double> sum(const char* label, long long n, const F& f) { return blocks<K, false>(label, n, f); }
  // f(i, double* out) raises out[c] to index i's values; out starts at -inf. Order-independent by nature, done in
  // the same blocks so that one scratch serves both.
  template <int K, class F> std::vector<double> max(const char* label, long long n, const F& f) { return blocks<K, true>(label, n, f); }

  template <int K, bool Max, class F> std::vector<double> blocks(const char* label, long long n, const F& f) {
    const long long nb = (n + kBlock - 1) / kBlock;
    if (static_cast<long long>(scratch.extent(0)) < nb || static_cast<int>(scratch.extent(1)) < K)
      scratch = Scratch("rd::BlockSum", nb > 0 ? nb : 1, K);
    auto s = scratch;
    constexpr double init = Max ? -1e300 : 0.0;
    Kokkos::parallel_for(
        label, Kokkos::RangePolicy<Space>(0, nb), KOKKOS_LAMBDA(const long long b) {
          double acc[K];
          for (int c = 0; c < K; ++c) acc[c] = init;
          const long long end = (b + 1) * kBlock < n ? (b + 1) * kBlock : n;
          for (long long i = b * kBlock; i < end; ++i) f(i, acc);
          for (int c = 0; c < K; ++c) s(b, c) = acc[c];
        });
    auto h = Kokkos::create_mirror_view(s);
    Kokkos::deep_copy(h, s);
    ++round_trips;
    bytes += nb * K * static_cast<long long>(sizeof(double));
    std::vector<double> out(K, init);
    for (long long b = 0; b < nb; ++b)
      for (int c = 0; c < K; ++c) out[c] = Max ? (h(b, c) > out[c] ? h(b, c) : out[c]) : out[c] + h(b, c);
    return out;
  }
};

}  // namespace rd
