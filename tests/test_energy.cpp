// Energy: conservation without damping and friction (and its second-order convergence in dt), and the full
// balance with dashpots, friction, rolling resistance and local damping.
#include <catch2/catch.hpp>
#include <cmath>

#include "helpers.hpp"

using namespace rd;

namespace {

// A dense bouncing 2D bed in a box: frictionless, undamped linear springs.
EngineConfig bouncing_bed(double dt) {
  EngineConfig c = test::config(2, test::linear(1e5, 0.0, 0.0, 0.0));
  c.domain_lo = {0, 0, 0};
  c.domain_hi = {0.3, 0.6, 0};
  c.gravity = {0, -9.81, 0};
  c.dt = dt;
  c.skin = 0.001;
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0}), test::plane({0, 0, 0}, {1, 0, 0}), test::plane({0.3, 0, 0}, {-1, 0, 0}),
             test::plane({0, 0.6, 0}, {0, -1, 0})};
  GenerationSpec g;
  g.lo = {0, 0, 0};
  g.hi = {0.3, 0.3, 0};
  g.class_lo = {0.004};
  g.class_hi = {0.007};
  g.cum = {1.0};
  g.count = 400;
  g.random_velocity = 1.0;
  c.blocks = {g};
  return c;
}

double total(const EnergyReport& e) { return e.kinetic() + e.elastic + e.gravity_potential; }

// Largest |E(t) - E(0)| / E(0) over `duration`, sampled every 100 steps.
double drift(double dt, double duration) {
  auto e = test::engine(bouncing_bed(dt));
  e->generate();
  e->run(1);
  const double e0 = total(e->energies());
  double worst = 0;
  const long long n = std::llround(duration / dt);
  for (long long s = 0; s < n; s += 100) {
    e->run(100);
    worst = std::max(worst, std::fabs(total(e->energies()) - e0) / e0);
  }
  return worst;
}

}  // namespace

TEST_CASE("undamped frictionless bed conserves energy to 1e-3 over 1e5 steps, error ~ dt^2", "[energy]") {
  // smallest pair: m = 2500 pi 0.004^2 = 0.126 kg, m_c = 0.063, omega = 1260 1/s, contact 2.5e-3 s
  const double tc = M_PI / std::sqrt(1e5 / (2500 * M_PI * 0.004 * 0.004 / 2));
  const double dt = 0.02 * tc;
  const double duration = 1e5 * dt;
  const double e1 = drift(dt, duration);
  const double e2 = drift(dt / 2, duration);
  INFO("dt " << dt << " s: relative drift " << e1 << "; dt/2: " << e2 << "; ratio " << e1 / e2);
  CHECK(e1 < 1e-3);
  CHECK(e1 / e2 > 2.8);
  CHECK(e1 / e2 < 6.0);
}

TEST_CASE("energy balance closes with dashpots, friction, rolling resistance and local damping", "[energy]") {
  ContactParams p = test::linear(1e6, 1e6, 0.3, 0.4);
  p.mu_r = 0.05;
  EngineConfig c = test::config(2, p);
  c.domain_lo = {-1, -1, 0};
  c.domain_hi = {3, 1, 0};
  c.dt = 1e-5;
  const double th = 15 * M_PI / 180;
  c.gravity = {9.81 * std::sin(th), -9.81 * std::cos(th), 0};  // slope: down-slope is +x
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
  c.local_damping = 0.0;
  auto e = test::engine(c);
  // a row of discs of different sizes resting on the slope and a second row on top: rolling, sliding, impacts
  ParticleInput in;
  for (int k = 0; k < 8; ++k) {
    const double r = 0.01 + 0.002 * (k % 3);
    in.x.insert(in.x.end(), {0.05 * k, r});
    in.radius.push_back(r);
  }
  for (int k = 0; k < 4; ++k) {
    in.x.insert(in.x.end(), {0.025 + 0.1 * k, 0.05});
    in.radius.push_back(0.01);
  }
  e->set_particles(in);
  e->run(1);
  const EnergyReport a = e->energies();
  e->run(20000);
  e->set_local_damping(0.3);
  e->run(20000);
  const EnergyReport b = e->energies();
  const double w_gravity = a.gravity_potential - b.gravity_potential;
  const double change = (b.kinetic() - a.kinetic()) + (b.elastic - a.elastic);
  const double lost = b.dissipated() - a.dissipated();
  INFO("gravity work " << w_gravity << " J, change of kinetic+elastic " << change << " J, dissipated " << lost << " J (normal "
                       << b.diss_normal << ", shear " << b.diss_shear << ", friction " << b.diss_friction << ", rolling " << b.diss_rolling
                       << ", local " << b.diss_local << ")");
  CHECK(b.diss_shear > 0);
  CHECK(b.diss_rolling > 0);
  CHECK(b.diss_local > 0);
  CHECK(b.kinetic_rotation > 0);
  CHECK(change + lost == Approx(w_gravity).epsilon(0.01));
}

TEST_CASE("a moving wall's work enters the energy balance", "[energy]") {
  ContactParams p = test::linear(1e6, 1e6, 0.2, 0.5);
  EngineConfig c = test::config(2, p);
  c.domain_lo = {-1, -1, 0};
  c.domain_hi = {1, 1, 0};
  c.dt = 1e-5;
  c.gravity = {0, 0, 0};
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0}), test::plane({0, 0.1, 0}, {0, -1, 0})};
  c.walls[1].velocity = {0.0, -0.2, 0};  // a piston squeezing a column of discs
  auto e = test::engine(c);
  ParticleInput in;
  for (int k = 0; k < 5; ++k) {
    in.x.insert(in.x.end(), {0.001 * k, 0.01 + 0.02 * k});
    in.radius.push_back(0.0099);
  }
  e->set_particles(in);
  e->run(1);
  const EnergyReport a = e->energies();
  e->run(2000);
  const EnergyReport b = e->energies();
  const double change = (b.kinetic() - a.kinetic()) + (b.elastic - a.elastic) + (b.dissipated() - a.dissipated());
  INFO("wall work " << b.wall_work << " J");
  CHECK(b.wall_work > 0);
  CHECK(change == Approx(b.wall_work - a.wall_work).epsilon(0.01));
}
