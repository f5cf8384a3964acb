// count_to_volume (kernels/engine.hpp): how many particles of a gradation interval reach its volume, with the
// radii generate_particles gives them. Integer sums, so the count is the same for any thread count.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "kernels/particles.hpp"

namespace rd {

long long count_to_volume(const GenerationSpec& g, int c, long long first_id, std::uint64_t seed, int dim, double thickness, double target,
                          double& volume, const std::vector<double>& factors, long long phase) {
  volume = 0.0;
  if (!(target > 0.0)) return 0;
  const double shape = dim == 2 ? M_PI * thickness : 4.0 * M_PI / 3.0;
  const double lo = g.class_lo[c], hi = g.class_hi[c];
  const std::vector<double> f = factors.empty() ? std::vector<double>{1.0} : factors;
  const double fmin = *std::min_element(f.begin(), f.end()), fmax = *std::max_element(f.begin(), f.end());
  const double vmin = shape * std::pow(lo, dim) * fmin, vmax = shape * std::pow(hi, dim) * fmax;
  const double* fp = f.data();
  const auto nf = static_cast<long long>(f.size());
  const long long nmax = static_cast<long long>(std::ceil(target / vmin)) + 1;
  if (nmax > (1LL << 31)) throw std::runtime_error("gradation: more than 2^31 particles in one size interval");
  // fixed point: each volume below 2^31 units, so that 2^31 of them sum without overflow
  const double unit = vmax / 2147483648.0;
  const int within = static_cast<int>(g.within);
  const double mean = g.class_mean[c], sd = g.class_sd[c];
  using Policy = Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>;
  auto sum_first = [&](long long n) {  // summed volume of the first n candidates, in units
    long long s = 0;
    Kokkos::parallel_reduce(
        "rd::count_to_volume", Policy(0, n),
        [=](const long long k, long long& acc) {
          const double r = class_radius(seed, first_id + k, lo, hi, within, mean, sd);
          acc += std::llround(shape * std::pow(r, dim) * fp[(phase + k) % nf] / unit);
        },
        s);
    return s;
  };
  const long long want = std::llround(target / unit);
  // the smallest n whose first n candidates reach the target (sum_first is non-decreasing in n)
  long long a = 1, b = nmax;
  while (a < b) {
    const long long m = a + (b - a) / 2;
    if (sum_first(m) >= want) b = m;
    else a = m + 1;
  }
  long long n = a;
  const long long above = sum_first(n), below = n > 1 ? sum_first(n - 1) : 0;
  if (n > 1 && want - below < above - want) --n;  // the closer of the last two
  volume = static_cast<double>(n == a ? above : below) * unit;
  return n;
}

}  // namespace rd
