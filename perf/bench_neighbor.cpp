// Neighbour-list build cost per particle on a bed with radius ratio 20 (seed 000's range), against a bed of
// the small particles alone, on the same machine in the same run. Target (issue 2): ratio <= 3.
//
//   build/perf/rollerdem_bench_neighbor [--threads N] [--particles N]
//
// Both beds are deposited under gravity first (soft contacts, local damping) so that the list is built on
// a packed bed, then the list is rebuilt `repeats` times and the best and mean times are printed.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <numeric>

#include "core/runtime.hpp"
#include "kernels/engine.hpp"

using namespace rd;

namespace {

GenerationSpec block(double y0, double y1, double width, double r0, double r1, long long n) {
  GenerationSpec g;
  g.lo = {0, y0, 0};
  g.hi = {width, y1, 0};
  g.class_lo = {r0};
  g.class_hi = {r1};
  g.cum = {1.0};
  g.count = n;
  g.gap = 0.02;
  return g;
}

struct Timing {
  double best_ns, mean_ns, cell, threshold;
  long long n, large, pairs;
};

Timing measure(EngineConfig c, int repeats) {
  auto e = make_engine(c, needs_of(c));
  e->generate();
  e->set_local_damping(0.3);
  // settle: soft contacts and a coarse step, until the mean kinetic energy is below 1e-5 J (at most 5 s)
  for (int k = 0; k < 50; ++k) {
    e->run(static_cast<long long>(0.1 / c.dt));
    if (e->kinetic_energy() / e->num_particles() < 1e-5) break;
  }
  std::vector<double> t;
  for (int k = 0; k < repeats; ++k) {
    Kokkos::fence();
    const auto a = std::chrono::steady_clock::now();
    e->force_rebuild(false);
    Kokkos::fence();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  const double n = static_cast<double>(e->num_particles());
  const NeighborStats s = e->neighbor_stats();
  return {*std::min_element(t.begin(), t.end()) / n * 1e9, std::accumulate(t.begin(), t.end(), 0.0) / t.size() / n * 1e9, s.cell_size,
          s.large_threshold, e->num_particles(), s.large_particles, s.pairs};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"neighbour-list build cost: radius ratio 20 vs small particles only"};
  int threads = 1, repeats = 20;
  long long small_n = 4000;
  app.add_option("--threads", threads, "OpenMP threads");
  app.add_option("--particles", small_n, "number of small particles in each bed");
  app.add_option("--repeats", repeats, "list builds timed");
  CLI11_PARSE(app, argc, argv);
  KokkosSession kokkos(threads);

  const double width = 1.0, rs0 = 0.002, rs1 = 0.004;
  EngineConfig c;
  c.dim = 2;
  c.gravity = {0, -9.81, 0};
  c.domain_lo = {0, 0, 0};
  c.domain_hi = {width, 3.0, 0};
  c.dt = 5e-5;
  c.skin = 0.4 * rs0;
  ContactParams p;
  p.kn = p.ks = 2e4;
  p.mu = 0.3;
  p.beta_n = p.beta_s = 0.3;
  c.table = {p};
  c.density = {2650};
  c.walls.resize(3);
  c.walls[0].normal = {0, 1, 0};
  c.walls[1].normal = {1, 0, 0};
  c.walls[2].point = {width, 0, 0};
  c.walls[2].normal = {-1, 0, 0};
  c.track_energy = false;

  // Small only: small_n discs of 2-4 mm.
  EngineConfig small = c;
  small.blocks = {block(1.8, 2.95, width, rs0, rs1, small_n)};
  // Radius ratio 20: the same small discs plus large ones of 8-40 mm carrying about as much mass.
  EngineConfig wide = c;
  wide.blocks = {block(0.0, 1.2, width, 0.02, 0.04, 60), block(1.2, 1.8, width, 0.008, 0.02, 200), block(1.8, 2.95, width, rs0, rs1, small_n)};
  const Timing a = measure(small, repeats);
  const Timing b = measure(wide, repeats);
  fmt::print("neighbour build, {} thread(s), {} repeats, best (mean) ns per particle\n", threads, repeats);
  fmt::print("  small only     : {:8.1f} ({:8.1f}) ns  n = {}, pairs per particle {:.2f}, cell {:.4f} m\n", a.best_ns, a.mean_ns, a.n,
             double(a.pairs) / a.n, a.cell);
  fmt::print("  radius ratio 20: {:8.1f} ({:8.1f}) ns  n = {}, pairs per particle {:.2f}, cell {:.4f} m, threshold {:.4f} m, {} large\n",
             b.best_ns, b.mean_ns, b.n, double(b.pairs) / b.n, b.cell, b.threshold, b.large);
  fmt::print("ratio (best): {:.2f}   ratio (mean): {:.2f}   target <= 3\n", b.best_ns / a.best_ns, b.mean_ns / a.mean_ns);
  return 0;
}
