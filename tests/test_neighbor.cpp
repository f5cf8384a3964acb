// The Verlet pair list equals a brute-force search on random polydisperse beds (radius ratio 20, 2D and
// 3D, after many rebuilds; an asymmetric box), and no overlapping pair is ever missing in a moving bed with a moving
// wall. The reference is tests/brute_force.hpp's, with its own pair logic.
#include <catch2/catch.hpp>

#include "brute_force.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

EngineConfig bed(int dim, double rmin, double rmax, long long count, double v0) {
  EngineConfig c = test::config(dim, test::linear(1e5, 1e5, 0.3, 0.5));
  c.domain_lo = {0, 0, 0};
  c.domain_hi = {0.6, dim == 3 ? 0.75 : 1.0, dim == 3 ? 0.65 : 1.0};  // unequal cell counts per axis
  if (dim == 2) c.domain_hi[2] = 0;
  c.gravity = dim == 2 ? std::array<double, 3>{0, -9.81, 0} : std::array<double, 3>{0, 0, -9.81};
  c.dt = 2e-5;
  c.skin = 0.4 * rmin;
  GenerationSpec g;
  g.lo = {0.0, 0.0, 0.0};
  g.hi = {0.6, 0.6, 0.6};
  g.count = count;
  // two classes by number, half small, half large (radius ratio rmax / rmin)
  g.nclasses = 2;
  g.class_lo = {rmin, 0.5 * rmax};
  g.class_hi = {2 * rmin, rmax};
  g.cum = {0.5, 1.0};
  g.gap = 0.0;
  g.random_velocity = v0;
  c.blocks = {g};
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0}), test::plane({0, 0, 0}, {1, 0, 0}), test::plane({0.6, 0, 0}, {-1, 0, 0})};
  if (dim == 3) {
    c.walls[0] = test::plane({0, 0, 0}, {0, 0, 1});
    c.walls.push_back(test::plane({0, 0, 0}, {0, 1, 0}));
    c.walls.push_back(test::plane({0, 0.6, 0}, {0, -1, 0}));
  }
  return c;
}

}  // namespace

TEST_CASE("pair list equals brute force, radius ratio 20, after many rebuilds", "[neighbor]") {
  for (int dim : {2, 3}) {
    const double rmin = dim == 2 ? 0.0015 : 0.003, rmax = 20 * rmin;
    // Lattice spacing is set by rmax, so use a region wide enough for the count.
    EngineConfig c = bed(dim, rmin, rmax, dim == 2 ? 36 : 27, 0.5);
    c.blocks[0].hi = {0.6, 0.6, 0.6};
    // Mix in a dense block of small particles so that large particles sit among many small ones.
    GenerationSpec small;
    small.lo = dim == 3 ? std::array<double, 3>{0.0, 0.0, 0.3} : std::array<double, 3>{0.0, 0.3, 0.0};
    small.hi = {0.6, 0.6, 0.6};
    small.class_lo = {rmin};
    small.class_hi = {2 * rmin};
    small.cum = {1.0};
    small.count = dim == 2 ? 3000 : 4000;
    small.gap = 0.02;
    small.random_velocity = 0.5;
    c.blocks.push_back(small);
    c.blocks[0].hi[dim - 1] = 0.3;
    auto e = test::engine(c);
    e->generate();
    e->run(1);
    INFO("dim " << dim << ": cell " << e->neighbor_stats().cell_size << " m, large threshold " << e->neighbor_stats().large_threshold
                << " m, " << e->neighbor_stats().large_particles << " large particles");
    CHECK(e->neighbor_stats().large_particles > 0);
    CHECK(e->neighbor_stats().large_threshold < 0.5 * rmax);
    const test::ListCheck first = test::check_pair_list(*e);
    CHECK(first.missing == 0);
    CHECK(first.extra == 0);
    CHECK(first.duplicates == 0);
    CHECK(e->neighbor_list().id_i.size() > 500);  // not trivially empty
    for (int k = 0; k < 5; ++k) {
      e->run(400);
      e->force_rebuild(k % 2 == 0);
      CHECK(test::check_pair_list(*e).bad() == 0);
      CHECK(test::missing_contacts(*e) == 0);
    }
    CHECK(e->neighbor_stats().rebuilds > 6);
  }
}

TEST_CASE("no overlapping pair is ever missing in a moving bed with a moving wall", "[neighbor]") {
  EngineConfig c = bed(2, 0.004, 0.008, 800, 1.0);
  c.blocks[0].hi = {0.6, 0.44, 0};
  c.blocks[0].nclasses = 1;
  c.blocks[0].class_lo = {0.004};
  c.blocks[0].class_hi = {0.008};
  c.blocks[0].cum = {1.0};
  c.walls.push_back(test::plane({0, 0.45, 0}, {0, -1, 0}));  // a lid that moves down into the bed
  c.walls.back().velocity = {0, -0.5, 0};
  auto e = test::engine(c);
  e->generate();
  long long missing = 0;
  for (int s = 0; s < 3000; ++s) {
    e->run(1);
    missing += test::missing_contacts(*e);
  }
  CHECK(missing == 0);
  CHECK(e->neighbor_stats().rebuilds > 10);
  CHECK(e->count_contacts() > 100);
}
