// Time step: the estimates against hand values, seed 004's coarse 6.53e-6 s runs, and the hard limit is real
// (a resting particle is stable just below it and blows up just above).
#include <catch2/catch.hpp>
#include <cmath>

#include "core/timestep.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {
GenerationSpec block(double r0, double r1) {
  GenerationSpec g;
  g.class_lo = {r0};
  g.class_hi = {r1};
  g.cum = {1.0};
  g.count = 1;
  return g;
}
}  // namespace

TEST_CASE("hard limit: tangential-rotational mode sqrt(3) faster for discs, sqrt(3.5) for spheres", "[timestep]") {
  for (int dim : {2, 3}) {
    const double k = 1e6, r = 0.01, rho = 2000;
    EngineConfig c = test::config(dim, test::linear(k, k), rho);
    c.blocks = {block(r, r)};
    const TimestepReport t = estimate_timestep(c, 1.0);
    const double m = dim == 2 ? rho * M_PI * r * r : rho * 4.0 / 3.0 * M_PI * r * r * r;
    const double omega_n = std::sqrt(k / (m / 2));
    const double factor = dim == 2 ? std::sqrt(3.0) : std::sqrt(3.5);
    CHECK(t.hard_limit == Approx(2.0 / (factor * omega_n)).epsilon(1e-9));
    CHECK(t.limiting.find("tangential-rotational") != std::string::npos);
    // damping lowers it by sqrt(1 + beta^2) - beta, with the shear dashpot (2 beta_s sqrt(k_s m_c)) acting on a
    // mode of a third (discs) or 2/7 (spheres) of m_c: beta = factor * beta_s there. Without that correction
    // seed 002's beta 0.7 bed blew up below the "limit".
    EngineConfig d = c;
    d.table[0].beta_n = d.table[0].beta_s = 0.7;
    const double b = factor * 0.7;
    CHECK(estimate_timestep(d, 1.0).hard_limit / t.hard_limit == Approx(std::sqrt(1.0 + b * b) - b).epsilon(1e-9));
    // rotation locked: the normal mode limits
    EngineConfig l = c;
    l.rotation_locked = true;
    CHECK(estimate_timestep(l, 1.0).hard_limit == Approx(2.0 / omega_n).epsilon(1e-9));
  }
}

TEST_CASE("seed 004: eq. 8 gives 6.53e-6 s, which is below the hard limit and above the recommendation", "[timestep]") {
  // Table 2: spheres 6-10 mm, 2200 kg/m^3, k_n = k_s = 1.86e6 N/m, beta 0.1, rotation locked
  ContactParams p = test::linear(1.86e6, 1.86e6, 0.1, 0.306);
  EngineConfig c = test::config(3, p, 2200);
  c.rotation_locked = true;
  c.blocks = {block(0.003, 0.005)};
  c.walls = {test::plane({0, 0, 0}, {0, 0, 1})};
  const TimestepReport t = estimate_timestep(c, 1.0);
  CHECK(t.seed004 == Approx(6.53e-6).epsilon(0.01));
  CHECK(t.hard_limit > 6.53e-6);
  CHECK(t.recommended < 6.53e-6);
}

TEST_CASE("the hard limit is real: stable just below, unstable just above", "[timestep]") {
  // One disc resting on a wall (normal mode only, undamped): central differences are stable for
  // dt < 2 / omega with omega = sqrt(k / m).
  const double k = 1e6, r = 0.01;
  EngineConfig c = test::config(2, test::linear(k, 0.0));
  c.gravity = {0, -9.81, 0};
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
  const double m = 2500 * M_PI * r * r;
  const double limit = 2.0 / std::sqrt(k / m);
  auto largest_speed = [&](double dt) {
    EngineConfig cc = c;
    cc.dt = dt;
    auto e = test::engine(cc);
    ParticleInput in;
    in.radius = {r};
    in.x = {0.0, r - 1.5 * m * 9.81 / k};  // 1.5x the static overlap: oscillates without leaving the wall
    e->set_particles(in);
    double vmax = 0;
    for (int s = 0; s < 40; ++s) {
      e->run(50);
      vmax = std::max(vmax, e->diagnose().max_speed);
    }
    return vmax;
  };
  const double below = largest_speed(0.97 * limit), above = largest_speed(1.03 * limit);
  INFO("limit " << limit << " s; largest speed over 2000 steps: below " << below << " m/s, above " << above << " m/s");
  CHECK(below < 0.01);
  CHECK(above > 100 * below);
}
