// Deterministic sums: the result does not depend on the thread count or backend. Values are summed in
// fixed blocks of kBlock indices (in parallel over blocks, in order inside a block), then the block sums are
// added in order (on the host, or on a device, one thread per value, so that only the K sums are copied).
// Kokkos' own parallel_reduce combines per-thread partial sums and would change the last bits with the number
// of threads.
#pragma once
#include <vector>

#include "backends/spaces.hpp"

namespace rd {

constexpr int kBlock = 1024;

// A running block total and the next block's value: their sum, or their larger. The one rule of BlockSum's host
// and device paths, so that both give the same bits.
template <bool Max> KOKKOS_INLINE_FUNCTION double block_combine(double a, double x) { return Max ? (x > a ? x : a) : a + x; }

template <class Space> struct BlockSum {
  using Scratch = Kokkos::View<double**, Kokkos::LayoutRight, typename Space::memory_space>;
  using Total = Kokkos::View<double*, typename Space::memory_space>;
  Scratch scratch;
  Total total;                           // the sum of the block sums (K values) where sum_in_place left it, or a device's
  long long round_trips = 0, bytes = 0;  // the sums copied to the host (HostTraffic: K doubles each, as a device copies)

  // f(i, double* out) adds index i's K values to out[0..K-1].
  template <int K, class F> std::vector<double> sum(const char* label, long long n, const F& f) { return blocks<K, false>(label, n, f); }
  // f(i, double* out) raises out[c] to index i's values; out starts at -inf. Order-independent by nature, done in
  // the same blocks so that one scratch serves both.
  template <int K, class F> std::vector<double> max(const char* label, long long n, const F& f) { return blocks<K, true>(label, n, f); }

  template <int K, bool Max, class F> std::vector<double> blocks(const char* label, long long n, const F& f) {
    const long long nb = fill<K, Max>(label, n, f);
    ++round_trips;
    bytes += K * static_cast<long long>(sizeof(double));
    std::vector<double> out(K);
    if constexpr (host_sums) {
      combine_on_host<K, Max>(nb, out.data());
    } else {
      // On a device the block sums are added there, in the same order as the host loop above (bitwise the same
      // sum), so K values cross instead of one row per 1024 indices (issue 15 item 5: a drum's load every step).
      combine_on_device<K, Max>(label, nb);
      auto h = Kokkos::create_mirror_view(total);
      Kokkos::deep_copy(h, total);
      for (int c = 0; c < K; ++c) out[c] = h(c);
    }
    return out;
  }

  // The sum left where the space computes (`total`, K values, the same bits as sum()), for a kernel to read: no
  // copy to the host (the machine's load, kernels/machine_step.hpp). On a host space the host adds the blocks.
  template <int K, class F> Total sum_in_place(const char* label, long long n, const F& f) {
    const long long nb = fill<K, false>(label, n, f);
    if (static_cast<int>(total.extent(0)) < K) total = Total("rd::BlockSum_total", K);
    if constexpr (host_sums) {
      combine_on_host<K, false>(nb, total.data());
    } else {
      combine_on_device<K, false>(label, nb);
    }
    return total;
  }

  // (public: a CUDA lambda's enclosing member function may not be private)
  static constexpr bool host_sums = host_reaches<Space>;

  // Each block's K values into scratch(b, 0..K-1); the number of blocks.
  template <int K, bool Max, class F> long long fill(const char* label, long long n, const F& f) {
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
    return nb;
  }
  // The block sums added in block order into out[0..K-1] on the host (a host space), as combine_on_device does.
  template <int K, bool Max> void combine_on_host(long long nb, double* out) const {
    Space().fence();
    for (int c = 0; c < K; ++c) {
      double a = Max ? -1e300 : 0.0;
      for (long long b = 0; b < nb; ++b) a = block_combine<Max>(a, scratch(b, c));
      out[c] = a;
    }
  }
  // The block sums added in block order into total(0..K-1), one thread per value.
  template <int K, bool Max> void combine_on_device(const char* label, long long nb) {
    if (static_cast<int>(total.extent(0)) < K) total = Total("rd::BlockSum_total", K);
    auto tt = total;
    auto s = scratch;
    constexpr double init = Max ? -1e300 : 0.0;
    Kokkos::parallel_for(
        label, Kokkos::RangePolicy<Space>(0, K), KOKKOS_LAMBDA(const int c) {
          double a = init;
          for (long long b = 0; b < nb; ++b) a = block_combine<Max>(a, s(b, c));
          tt(c) = a;
        });
  }
};

}  // namespace rd
