// Friction and rolling resistance of one particle on a wall, against the rigid-body answers. Gravity is
// ramped in (and tilted instead of the wall) so that the undamped springs do not overshoot.
#include <catch2/catch.hpp>
#include <cmath>

#include "helpers.hpp"

using namespace rd;

namespace {

constexpr double g0 = 9.81, R = 0.01;

struct Slope {
  std::unique_ptr<IEngine> e;
  double theta;
  int dim;
  // gravity tilted by theta: down-slope is +x, the wall normal is the last axis
  std::array<double, 3> gravity(double f) const {
    std::array<double, 3> g{0, 0, 0};
    g[0] = f * g0 * std::sin(theta);
    g[dim - 1] = -f * g0 * std::cos(theta);
    return g;
  }
};

Slope make(int dim, double theta_deg, ContactParams p, bool rotation, double v0 = 0.0) {
  EngineConfig c = test::config(dim, p);
  c.domain_lo = {-10, -1, -1};
  c.domain_hi = {10, 1, 1};
  c.dt = 1e-5;
  c.rotation_locked = !rotation;
  std::array<double, 3> n{0, 0, 0};
  n[dim - 1] = 1;
  c.walls = {test::plane({0, 0, 0}, n)};
  Slope s{test::engine(c), theta_deg * M_PI / 180, dim};
  ParticleInput in;
  in.x.assign(dim, 0.0);
  in.v.assign(dim, 0.0);
  in.w.assign(dim == 2 ? 1 : 3, 0.0);
  in.radius = {R};
  in.x[dim - 1] = R;  // touching, no overlap: gravity is ramped in
  in.v[0] = v0;
  if (rotation) {
    if (dim == 2) in.w[0] = -v0 / R;  // rolling to +x
    else in.w[1] = v0 / R;            // 3D: w_y > 0 rolls along +x on a floor with normal +z
  }
  s.e->set_particles(in);
  return s;
}

// Ramps gravity from 0 to full over `ramp` seconds.
void ramp(Slope& s, double ramp) {
  const double dt = s.e->config().dt;
  const int n = static_cast<int>(ramp / dt / 20);
  for (int k = 1; k <= n; ++k) {
    s.e->set_gravity(s.gravity(double(k) / n));
    s.e->run(20);
  }
}

double xpos(Slope& s) { return s.e->snapshot().x[0]; }
double xvel(Slope& s) { return s.e->snapshot().v[0]; }

double acceleration(Slope& s, double span) {
  const double t0 = s.e->time(), v0 = xvel(s);
  s.e->run(static_cast<long long>(std::llround(span / s.e->config().dt)));
  return (xvel(s) - v0) / (s.e->time() - t0);
}

// Dashpot mode 3: no shear dashpot while sliding, else it would cap the sliding speed (PFC mode 0).
ContactParams frictional(double mu, double mu_r = 0.0) {
  ContactParams p = test::linear(1e7, 1e7, 0.3, mu);
  p.mu_r = mu_r;
  p.dashpot_mode = 3;
  return p;
}

}  // namespace

TEST_CASE("rotation locked: slides at g (sin - mu cos) above the friction angle, sticks below", "[friction]") {
  for (int dim : {2, 3}) {
    Slope s = make(dim, 30, frictional(0.3), false);
    ramp(s, 0.05);
    const double a = acceleration(s, 0.2);
    CHECK(a == Approx(g0 * (std::sin(s.theta) - 0.3 * std::cos(s.theta))).epsilon(0.01));

    Slope t = make(dim, 10, frictional(0.5), false);
    const double x0 = xpos(t);
    ramp(t, 0.05);
    t.e->run(50000);
    INFO("dim " << dim);
    CHECK(std::fabs(xpos(t) - x0) < 1e-6);
    CHECK(std::fabs(xvel(t)) < 1e-4);
  }
}

TEST_CASE("rotation free: rolls without slipping at 2/3 (disc) or 5/7 (sphere) g sin", "[friction]") {
  for (int dim : {2, 3}) {
    // tan 20 deg = 0.36 < 3 mu (disc) and 3.5 mu (sphere) with mu = 0.3: no slip
    Slope s = make(dim, 20, frictional(0.3), true);
    ramp(s, 0.05);
    const double a = acceleration(s, 0.2);
    const double k = dim == 2 ? 2.0 / 3.0 : 5.0 / 7.0;
    INFO("dim " << dim);
    CHECK(a == Approx(k * g0 * std::sin(s.theta)).epsilon(0.01));
    // rolling without slip: contact point at rest, v = w R
    const HostSnapshot h = s.e->snapshot();
    const double w = dim == 2 ? -h.w[0] : h.w[1];
    CHECK(w * R == Approx(h.v[0]).epsilon(1e-3));
  }
}

TEST_CASE("rolling resistance decelerates a rolling particle at mu_r g / (1 + I/(m R^2)) and holds it on a slope", "[friction][rolling]") {
  for (int dim : {2, 3}) {
    const double mu_r = 0.1;
    Slope s = make(dim, 0, frictional(0.5, mu_r), true, 0.5);
    ramp(s, 0.02);
    const double a = acceleration(s, 0.2);
    const double k = dim == 2 ? 2.0 / 3.0 : 5.0 / 7.0;  // 1 / (1 + I / (m R^2))
    INFO("dim " << dim);
    CHECK(-a == Approx(k * mu_r * g0).epsilon(0.02));

    // tan(theta) = 0.5 mu_r: the rolling spring holds the particle
    Slope t = make(dim, std::atan(0.5 * 0.2) * 180 / M_PI, frictional(0.5, 0.2), true);
    const double x0 = xpos(t);
    ramp(t, 0.05);
    t.e->run(50000);
    CHECK(std::fabs(xpos(t) - x0) < 1e-6);
    // and without rolling resistance the same particle rolls away
    Slope u = make(dim, std::atan(0.5 * 0.2) * 180 / M_PI, frictional(0.5, 0.0), true);
    ramp(u, 0.05);
    u.e->run(50000);
    CHECK(xpos(u) - x0 > 1e-3);
  }
}

TEST_CASE("set_contact_table changes the friction of a running engine (deposition friction)", "[friction]") {
  // sliding on a flat wall at 1 m/s, rotation locked: decelerates at mu g, first with mu 0.5, then 0.1
  for (const int dim : {2, 3}) {
    Slope s = make(dim, 0.0, frictional(0.5), false, 0.0);
    ramp(s, 0.02);
    s.e->set_velocity_all({1.0, 0.0, 0.0});
    const double a1 = acceleration(s, 0.02);
    std::vector<ContactParams> t = s.e->config().table;
    t[0].mu = 0.1;
    s.e->set_contact_table(t);
    const double a2 = acceleration(s, 0.02);
    s.e->set_contact_table(s.e->config().table);
    const double a3 = acceleration(s, 0.02);
    INFO("dim " << dim << ": " << a1 << " " << a2 << " " << a3);
    CHECK(a1 == Approx(-0.5 * g0).epsilon(0.02));
    CHECK(a2 == Approx(-0.1 * g0).epsilon(0.02));
    CHECK(a3 == Approx(-0.5 * g0).epsilon(0.02));
  }
}
