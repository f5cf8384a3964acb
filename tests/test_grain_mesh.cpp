// Breakable grains (issue 16 items 2 and 5; core/grain_mesh.hpp): seed 000's outlines meshed into triangles, the
// fragments of a hand-built specimen, Marsal's breakage ratio on known samples, and a meshed grain crushed between
// two plates breaking into fragments.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "core/clump.hpp"
#include "core/grain_mesh.hpp"
#include "helpers.hpp"

namespace rd {

TEST_CASE("grains: seed 000 outlines mesh into 15-18 triangles that tile them", "[grain]") {
  // n = 5 or 6 vertices (6 with probability 0.37: 16.1 triangles per grain on average, the seed's 8,672 / 537), angle
  // irregularity c = 0.5 (neither is given)
  int tmin = 1 << 30, tmax = 0, low_angle = 0;
  double tsum = 0, amin = 180;
  const int grains = 1000;
  for (int g = 0; g < grains; ++g) {
    const int n = (g * 37) % 100 < 37 ? 6 : 5;
    const std::vector<Point2> outline = random_convex_outline(n, 0.5, 0.05, 7, g);
    const GrainMesh m = mesh_grain(outline);
    const int t = static_cast<int>(m.triangles.size());
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
    tsum += t;
    amin = std::min(amin, m.min_angle_deg);
    low_angle += m.min_angle_deg < 10.0;
    REQUIRE(t == 3 * n);
    REQUIRE(m.shared.size() == static_cast<std::size_t>(4 * n));
    double area = 0;
    for (const auto& tr : m.triangles) {
      const double a = polygon_props({tr[0], tr[1], tr[2]}).area;
      REQUIRE(a > 0);
      area += a;
    }
    REQUIRE(area == Approx(polygon_props(outline).area).epsilon(1e-12));
    // each shared edge joins two different triangles, no edge twice
    std::set<std::pair<int, int>> seen;
    for (const auto& s : m.shared) {
      REQUIRE(s.a < s.b);
      REQUIRE(seen.insert({s.a, s.b}).second);
    }
  }
  INFO("triangles per grain " << tmin << "-" << tmax << ", mean " << tsum / grains << "; smallest angle " << amin << " degrees, " << low_angle
                              << " grains below 10 degrees");
  CHECK(tmin >= 12);
  CHECK(tmax <= 20);
  CHECK(tsum / grains == Approx(16.1).epsilon(0.01));
  CHECK(amin >= 10.0);  // the rule's smallest corner with these outlines (measured 12.2 degrees)
  CHECK(low_angle == 0);
}

TEST_CASE("grains: fragments are the groups still bonded (a hand-built specimen)", "[grain]") {
  BondSnapshot b;
  b.n = 6;
  b.id_i = {0, 1, 2, 3, 4, 2};
  b.id_j = {1, 2, 3, 4, 5, 5};
  b.state = {kBondIntact, kBondTension, kBondIntact, kBondShear, kBondIntact, kBondShear};
  const std::vector<long long> f = fragment_of(7, b);  // particle 6 has no bond: a fragment of its own
  CHECK(f == std::vector<long long>{0, 0, 2, 2, 4, 4, 6});
  b.state[5] = kBondIntact;  // 2-5 holds: {2, 3, 4, 5} is one fragment
  CHECK(fragment_of(7, b) == std::vector<long long>{0, 0, 2, 2, 2, 2, 6});
}

TEST_CASE("grains: a fragment's smallest width and equal-area diameter (a square of two bonded triangles)", "[grain]") {
  const double a = 0.1;
  HostSnapshot s;
  s.n = 2;
  s.nvert = {3, 3};
  s.mass = {2.0, 3.0};
  s.vertices.assign(2 * 2 * kMaxPolygonVertices, 0.0);
  const double tri[2][6] = {{0, 0, a, 0, a, a}, {0, 0, a, a, 0, a}};
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 6; ++k) s.vertices[2 * i * kMaxPolygonVertices + k] = tri[i][k];
  BondSnapshot b;
  b.n = 1;
  b.id_i = {0};
  b.id_j = {1};
  b.state = {kBondIntact};
  std::vector<FragmentSize> f = fragment_sizes(s, b);
  REQUIRE(f.size() == 1);  // the square
  CHECK(f[0].triangles == 2);
  CHECK(f[0].mass == 5.0);
  CHECK(f[0].feret_min == Approx(a).epsilon(1e-12));
  CHECK(f[0].d_area == Approx(std::sqrt(4 * a * a / M_PI)).epsilon(1e-12));
  b.state = {kBondShear};
  f = fragment_sizes(s, b);
  REQUIRE(f.size() == 2);  // two right triangles: the least width is the height over the hypotenuse
  for (const auto& t : f) {
    CHECK(t.feret_min == Approx(a / std::sqrt(2.0)).epsilon(1e-12));
    CHECK(t.area == Approx(a * a / 2).epsilon(1e-12));
  }
  CHECK(fragment_sizes(s, b, true).size() == 1);  // as meshed: the square again
}

TEST_CASE("grains: Marsal's breakage ratio on samples whose answer is known", "[grain]") {
  const std::vector<double> sieves = {0.8, 0.4, 0.2, 0.1, 0.06, 0.04, 0.02, 0.01, 0.005};
  // all of it between 0.06 and 0.1 m before; after, half of it moved down one interval and a tenth into the pan
  const std::vector<double> s0 = {0.07, 0.09}, m0 = {5, 5};
  const std::vector<double> s1 = {0.07, 0.05, 0.001}, m1 = {4, 5, 1};
  CHECK(marsal_breakage(sieves, s0, m0, s1, m1) == Approx(60.0).epsilon(1e-12));
  CHECK(marsal_breakage(sieves, s0, m0, s0, m0) == 0.0);
  // a grain on a sieve's size is retained on it
  CHECK(marsal_breakage(sieves, {0.1}, {1}, {0.0999}, {1}) == Approx(100.0));
  CHECK_THROWS(marsal_breakage({0.1, 0.2}, s0, m0, s1, m1));
}

TEST_CASE("grains: a bonded grain crushed between two plates breaks into fragments", "[grain][bond]") {
  const double kn = 1e9, r = 0.05;
  // between its triangles: Table 6's contact, or a soft one (1 N/m; the bonds alone hold the grain together)
  for (bool soft : {false, true}) {
    EngineConfig c = test::config(2, test::linear(kn, kn, 0.2, 0.5), 2720);
    c.dt = 1e-6;  // 0.12 of the hard limit (the residual is the integration's: 1.4 % at 2 us, 0.5 % at 1 us with Table 6's contact)
    c.skin = 2e-3;
    c.walls = {test::plane({0, -r - 1e-3, 0}, {0, 1, 0}), test::plane({0, r + 1e-3, 0}, {0, -1, 0})};  // (clear of it)
    if (soft) {
      ContactParams between = c.table[0];
      between.kn = between.ks = 1.0;
      c.nmat = 2;
      c.table = {between, c.table[0], c.table[0], c.table[0]};
      c.density = {2720, 2720};
      for (auto& w : c.walls) w.material = 1;
    }
    ParticleInput in;
    const GrainMesh m = mesh_grain(random_convex_outline(6, 0.5, r, 3, 0));
    BondSpec proto;
    proto.tensile = proto.cohesion = 2e6;
    append_bonded_grain(in, m, {0, 0}, 0, kn, kn, proto);
    auto e = test::engine(c);
    e->set_particles(in);
    e->set_wall_velocity(1, {0, -0.5, 0});  // the top plate comes down at 0.5 m/s
    e->run(static_cast<long long>(0.04 / c.dt));  // 20 mm
    const BondSnapshot b = e->bond_snapshot();
    int broken = 0;
    for (int s : b.state) broken += s != kBondIntact;
    const std::vector<long long> f = fragment_of(e->num_particles(), b);
    const std::set<long long> pieces(f.begin(), f.end());
    const EnergyReport er = e->energies();
    // the work of the plate against what the grain holds and lost (bonds' release among it)
    const double residual = er.kinetic() + er.elastic + er.dissipated() - er.wall_work;
    INFO((soft ? "soft" : "Table 6") << " contacts between triangles: " << broken << " of " << b.n << " bonds broken, " << pieces.size()
                                     << " fragments, released " << er.diss_bond << " J; plate's work " << er.wall_work << " J, residual " << residual << " J");
    CHECK(broken > 0);
    CHECK(pieces.size() > 1);
    CHECK(er.diss_bond > 0.0);
    // the bonds, their release, the contacts between triangles and with the plates close
    CHECK(std::fabs(residual) < 0.01 * er.wall_work);
  }
}

}  // namespace rd
