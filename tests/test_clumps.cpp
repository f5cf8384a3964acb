// Clumps (kernels/bodies.hpp): a torque-free asymmetric body against Euler's solution in Jacobi elliptic functions
// (Landau & Lifshitz, Mechanics, sec. 37) and the intermediate axis's flip period; a 2D body keeps its spin
// exactly; a two-pebble body dropped flat on a wall rebounds as one contact of stiffness 2k and damping ratio
// sqrt(2) beta; a one-pebble body moves as the disc it replaces; pebbles of one body never pair; re-sorts and a
// restart leave a clump bed's trajectory bitwise the same.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "kernels/engine.hpp"
#include "kernels/shape.hpp"

using namespace rd;

namespace {

// sn, cn, dn of u for the parameter m = k^2 in [0, 1), by the arithmetic-geometric mean (Abramowitz & Stegun 16.4).
void jacobi(double u, double m, double& sn, double& cn, double& dn) {
  if (m < 1e-15) {
    sn = std::sin(u);
    cn = std::cos(u);
    dn = 1.0;
    return;
  }
  double a[32], c[32];
  a[0] = 1.0;
  c[0] = std::sqrt(m);
  double b = std::sqrt(1.0 - m);
  int n = 0;
  while (std::fabs(c[n]) > 1e-16 && n < 30) {
    a[n + 1] = 0.5 * (a[n] + b);
    c[n + 1] = 0.5 * (a[n] - b);
    b = std::sqrt(a[n] * b);
    ++n;
  }
  double phi = std::ldexp(a[n] * u, n);
  for (int k = n; k > 0; --k) phi = 0.5 * (phi + std::asin(c[k] / a[k] * std::sin(phi)));
  sn = std::sin(phi);
  cn = std::cos(phi);
  dn = std::sqrt(1.0 - m * sn * sn);
}

double elliptic_k(double m) {  // K(m) = pi / (2 AGM(1, sqrt(1 - m)))
  double a = 1.0, b = std::sqrt(1.0 - m);
  for (int k = 0; k < 40 && std::fabs(a - b) > 1e-16 * a; ++k) {
    const double t = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = t;
  }
  return M_PI / (2.0 * a);
}

// Euler's torque-free motion from w(0) = (w1, 0, w3) in the principal frame (I1 < I2 < I3): near axis 3 (L^2 > 2 E I2)
// w3 goes with dn, near axis 1 w1 does; w2 = B sn(lambda t) in both.
struct EulerSolution {
  double I[3], amp[3], lambda = 0, m = 0;
  int dn_axis = 2;  // 0 or 2: the axis near which it spins
  EulerSolution(const double In[3], double w1, double w3) {
    for (int k = 0; k < 3; ++k) I[k] = In[k];
    const double L2 = I[0] * I[0] * w1 * w1 + I[2] * I[2] * w3 * w3, E2 = I[0] * w1 * w1 + I[2] * w3 * w3;
    const int a = L2 > E2 * I[1] ? 2 : 0, c = 2 - a;  // a: the dn axis, c: the cn axis
    dn_axis = a;
    amp[a] = std::sqrt(std::fabs((L2 - E2 * I[c]) / (I[a] * (I[a] - I[c]))));
    amp[c] = std::sqrt(std::fabs((E2 * I[a] - L2) / (I[c] * (I[a] - I[c]))));
    amp[1] = std::sqrt(std::fabs((E2 * I[a] - L2) / (I[1] * (I[a] - I[1]))));
    lambda = std::sqrt(std::fabs((I[a] - I[1]) * (L2 - E2 * I[c]) / (I[0] * I[1] * I[2])));
    m = std::fabs((I[1] - I[c]) * (E2 * I[a] - L2) / ((I[a] - I[1]) * (L2 - E2 * I[c])));
  }
  void at(double t, double w[3]) const {
    double sn, cn, dn;
    jacobi(lambda * t, m, sn, cn, dn);
    w[dn_axis] = amp[dn_axis] * dn;
    w[2 - dn_axis] = amp[2 - dn_axis] * cn;
    w[1] = amp[1] * sn;  // I2 w2' = (I3 - I1) w3 w1 > 0 at t = 0: w2 rises
  }
  double period() const { return 4.0 * elliptic_k(m) / lambda; }
};

void rotate_q(const double q[4], const double v[3], double o[3], bool back) {
  const double w = q[0], x = back ? -q[1] : q[1], y = back ? -q[2] : q[2], z = back ? -q[3] : q[3];
  o[0] = (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
  o[1] = 2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
  o[2] = 2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

// One free body of three pebbles (their places do not enter a torque-free motion), inertia I, orientation q0, body-
// frame angular velocity wb0; no walls, no gravity.
std::unique_ptr<IEngine> free_body(const double I[3], const double q0[4], const double wb0[3], double dt) {
  EngineConfig c = test::config(3, test::linear(1e5, 1e5));
  c.dt = dt;
  c.domain_lo = {-1, -1, -1};
  c.domain_hi = {1, 1, 1};
  ParticleInput in;
  const double off[3][3] = {{0.02, 0.0, 0.0}, {-0.01, 0.015, 0.0}, {0.0, -0.01, 0.012}};
  for (int p = 0; p < 3; ++p) {
    double r[3];
    rotate_q(q0, off[p], r, false);
    for (int d = 0; d < 3; ++d) in.x.push_back(r[d]);
    in.radius.push_back(0.01);
    in.body.push_back(0);
  }
  double ww[3];
  rotate_q(q0, wb0, ww, false);
  in.bodies.x = {0, 0, 0};
  in.bodies.v = {0, 0, 0};
  in.bodies.q = {q0[0], q0[1], q0[2], q0[3]};
  in.bodies.w = {ww[0], ww[1], ww[2]};
  in.bodies.mass = {1.0};
  in.bodies.inertia = {I[0], I[1], I[2]};
  auto e = test::engine(c);
  e->set_particles(in);
  e->run(0);
  return e;
}

void body_frame_omega(const BodySnapshot& b, double wb[3]) {
  const double q[4] = {b.q[0], b.q[1], b.q[2], b.q[3]}, w[3] = {b.w[0], b.w[1], b.w[2]};
  rotate_q(q, w, wb, true);
}

double angular_momentum(const BodySnapshot& b) {  // |L| = |I w_body|
  double wb[3];
  body_frame_omega(b, wb);
  double s = 0;
  for (int k = 0; k < 3; ++k) s += b.inertia[k] * b.inertia[k] * wb[k] * wb[k];
  return std::sqrt(s);
}

}  // namespace

TEST_CASE("a torque-free asymmetric clump follows Euler's solution near its major and minor axes, near the intermediate one it flips",
          "[clump][body]") {
  const double I[3] = {1e-3, 2e-3, 3e-3};
  double q0[4] = {0.9, 0.1, 0.3, -0.2};
  const double qn = std::sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] + q0[3] * q0[3]);
  for (double& v : q0) v /= qn;
  for (int near : {2, 0}) {
    const double w1 = near == 2 ? 0.5 : 10.0, w3 = near == 2 ? 10.0 : 0.5;
    const EulerSolution ref(I, w1, w3);
    REQUIRE(ref.dn_axis == near);
    const double wb0[3] = {w1, 0.0, w3};
    const double T = ref.period(), dt = T / 20000.0;
    auto e = free_body(I, q0, wb0, dt);
    const double E0 = e->kinetic_energy(), L0 = angular_momentum(e->bodies());
    double worst[3] = {0, 0, 0}, drift_e = 0, drift_l = 0;
    const long long per = 20000;
    for (int k = 1; k <= 20 * 20; ++k) {  // 20 periods, compared 20 times per period
      e->run(per / 20);
      const BodySnapshot b = e->bodies();
      double wb[3], wr[3];
      body_frame_omega(b, wb);
      ref.at(e->time(), wr);
      for (int a = 0; a < 3; ++a) worst[a] = std::max(worst[a], std::fabs(wb[a] - wr[a]) / ref.amp[a]);
      if (k % 20 == 0) {
        drift_e = std::max(drift_e, std::fabs(e->kinetic_energy() / E0 - 1.0) / (k / 20));
        drift_l = std::max(drift_l, std::fabs(angular_momentum(b) / L0 - 1.0) / (k / 20));
      }
    }
    INFO("near axis " << near + 1 << ": period " << T << " s, largest error of w1, w2, w3 over their amplitudes " << worst[0] << ", " << worst[1]
                      << ", " << worst[2] << "; energy drift " << drift_e << ", |L| drift " << drift_l << " per period");
    for (int a = 0; a < 3; ++a) CHECK(worst[a] < 0.005);
    CHECK(drift_e < 1e-8);
    CHECK(drift_l < 1e-8);
  }
  // 1 % off the intermediate axis: w2 changes sign every half period of Euler's solution, 2 K(m) / lambda
  {
    const double wb0[3] = {0.1, 10.0, 0.1};
    const double L2 = I[0] * I[0] * 0.01 + I[1] * I[1] * 100.0 + I[2] * I[2] * 0.01, E2 = I[0] * 0.01 + I[1] * 100.0 + I[2] * 0.01;
    // the solution's parameter and rate for these E and L (the branch L^2 > 2 E I2 or below it, as EulerSolution)
    const int a = L2 > E2 * I[1] ? 2 : 0, c = 2 - a;
    const double lambda = std::sqrt(std::fabs((I[a] - I[1]) * (L2 - E2 * I[c]) / (I[0] * I[1] * I[2])));
    const double m = std::fabs((I[1] - I[c]) * (E2 * I[a] - L2) / ((I[a] - I[1]) * (L2 - E2 * I[c])));
    REQUIRE(m < 1.0);
    REQUIRE(m > 0.99);
    const double T = 4.0 * elliptic_k(m) / lambda, dt = T / 40000.0;
    auto e = free_body(I, q0, wb0, dt);
    std::vector<double> crossings;
    double last = 10.0;
    for (long long s = 0; s < 40000LL * 3 && crossings.size() < 5; ++s) {
      e->run(1);
      double wb[3];
      body_frame_omega(e->bodies(), wb);
      if ((wb[1] > 0) != (last > 0)) crossings.push_back(e->time());
      last = wb[1];
    }
    REQUIRE(crossings.size() >= 3);
    const double half = (crossings.back() - crossings.front()) / (crossings.size() - 1);
    INFO("flip: w2 changes sign every " << half << " s; Euler's solution: 2 K / lambda = " << 0.5 * T << " s (m = " << m << ")");
    CHECK(std::fabs(2.0 * half / T - 1.0) < 0.02);
  }
}

TEST_CASE("a spinning 2D clump keeps its angular velocity exactly and turns its pebbles with it", "[clump][body]") {
  EngineConfig c = test::config(2, test::linear(1e5, 1e5));
  c.dt = 1e-5;
  ParticleInput in;
  in.x = {0.01, 0.0, -0.005, 0.008, -0.004, -0.009};
  in.radius = {0.006, 0.005, 0.004};
  in.body = {0, 0, 0};
  in.bodies.x = {0.0, 0.0};
  in.bodies.v = {0.0, 0.0};
  in.bodies.q = {0.0, 0, 0, 0};
  in.bodies.w = {5.0};
  in.bodies.mass = {0.2};
  in.bodies.inertia = {1e-5, 0, 0};
  auto e = test::engine(c);
  e->set_particles(in);
  e->run(1000);
  const BodySnapshot b = e->bodies();
  CHECK(b.w[0] == 5.0);  // no torque: bitwise
  CHECK(b.q[0] == Approx(5.0 * 1000 * 1e-5).epsilon(1e-12));
  const HostSnapshot s = e->snapshot();
  const double a = b.q[0], ca = std::cos(a), sa = std::sin(a);
  for (int p = 0; p < 3; ++p) {
    const double ox = in.x[2 * p], oy = in.x[2 * p + 1];
    CHECK(s.x[2 * p] == Approx(ca * ox - sa * oy).margin(1e-14));
    CHECK(s.x[2 * p + 1] == Approx(sa * ox + ca * oy).margin(1e-14));
    CHECK(s.w[p] == 5.0);
    // v = w x r
    CHECK(s.v[2 * p] == Approx(-5.0 * s.x[2 * p + 1]).margin(1e-14));
    CHECK(s.v[2 * p + 1] == Approx(5.0 * s.x[2 * p]).margin(1e-14));
  }
}

TEST_CASE("a two-pebble clump dropped flat on a wall rebounds as one contact of stiffness 2k and damping ratio sqrt(2) beta", "[clump][body]") {
  const double k = 1e5, beta = 0.1, r = 0.005, M = 0.01, v0 = 0.5;
  ContactParams p = test::linear(k, k, beta, 0.0);
  p.dashpot_mode = 0;
  EngineConfig c = test::config(3, p);
  c.walls = {test::plane({0, 0, 0}, {0, 0, 1})};
  const double w0 = std::sqrt(2 * k / M), zeta = std::sqrt(2.0) * beta;
  c.dt = 2 * M_PI / w0 / 2000.0;
  ParticleInput in;
  const double z0 = r + 1e-4;
  in.x = {-0.006, 0.0, z0, 0.006, 0.0, z0};
  in.radius = {r, r};
  in.body = {0, 0};
  in.bodies.x = {0, 0, z0};
  in.bodies.v = {0, 0, -v0};
  in.bodies.q = {1, 0, 0, 0};
  in.bodies.w = {0, 0, 0};
  in.bodies.mass = {M};
  in.bodies.inertia = {1e-7, 4e-7, 4e-7};
  auto e = test::engine(c);
  e->set_particles(in);
  double t_in = -1, t_out = -1, v_out = 0;
  for (int s = 0; s < 20000 && t_out < 0; ++s) {
    e->run(1);
    const BodySnapshot b = e->bodies();
    const double z = b.x[2];
    if (t_in < 0 && z < r) t_in = e->time();
    if (t_in > 0 && z >= r) {
      t_out = e->time();
      v_out = b.v[2];
    }
  }
  REQUIRE(t_out > 0);
  const double tc = M_PI / (w0 * std::sqrt(1 - zeta * zeta)), e_ref = std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta));
  INFO("contact time " << t_out - t_in << " s (2k: " << tc << " s), restitution " << v_out / v0 << " (" << e_ref << ")");
  CHECK((t_out - t_in) == Approx(tc).epsilon(0.01));
  CHECK(v_out / v0 == Approx(e_ref).epsilon(0.01));
  const BodySnapshot b = e->bodies();
  CHECK(std::fabs(b.w[1]) < 1e-9);  // flat: no turn
}

namespace {
// Discs (spheres) falling in a box onto a floor, with friction and local damping; `clumped`: each a one-pebble body
// of the same mass and inertia.
std::unique_ptr<IEngine> falling(int D, bool clumped, int n) {
  ContactParams p = test::linear(2e4, 1e4, 0.2, 0.4);
  EngineConfig c = test::config(D, p, 2500.0);
  c.gravity = {0, D == 2 ? -9.81 : 0.0, D == 3 ? -9.81 : 0.0};
  c.dt = 2e-5;
  c.local_damping = 0.1;
  c.walls = {test::plane({0, 0, 0}, D == 2 ? std::array<double, 3>{0, 1, 0} : std::array<double, 3>{0, 0, 1})};
  ParticleInput in;
  for (int i = 0; i < n; ++i) {
    const double r = 0.004 + 0.001 * ((i * 7) % 5) / 4.0;
    const double x = -0.05 + 0.011 * (i % 10), y = 0.006 + 0.011 * (i / 10) + 0.001 * (i % 3);
    if (D == 2) in.x.insert(in.x.end(), {x, y});
    else in.x.insert(in.x.end(), {x, 0.002 * (i % 4), y});
    in.radius.push_back(r);
    in.v.insert(in.v.end(), {0.01 * ((i % 5) - 2), 0.0});
    if (D == 3) in.v.push_back(-0.05);
    if (clumped) {
      double m, I;
      ball_mass_inertia(D, 2500.0, r, c.thickness, m, I);
      in.body.push_back(i);
      for (int d = 0; d < D; ++d) in.bodies.x.push_back(in.x[i * D + d]);
      for (int d = 0; d < D; ++d) in.bodies.v.push_back(in.v[i * D + d]);
      in.bodies.q.insert(in.bodies.q.end(), {D == 2 ? 0.0 : 1.0, 0.0, 0.0, 0.0});
      for (int d = 0; d < (D == 2 ? 1 : 3); ++d) in.bodies.w.push_back(0.0);
      in.bodies.mass.push_back(m);
      in.bodies.inertia.insert(in.bodies.inertia.end(), {I, D == 3 ? I : 0.0, D == 3 ? I : 0.0});
    }
  }
  auto e = test::engine(c);
  e->set_particles(in);
  return e;
}
}  // namespace

TEST_CASE("one-pebble clumps move as the discs they replace: bitwise in 2D, within 1e-12 in 3D", "[clump][body]") {
  {
    auto a = falling(2, false, 40), b = falling(2, true, 40);
    a->run(3000);
    b->run(3000);
    CHECK(a->count_contacts() > 10);
    CHECK(a->state_hash() == b->state_hash());  // x, v, w of every disc and pebble
  }
  {
    auto a = falling(3, false, 40), b = falling(3, true, 40);
    a->run(1000);
    b->run(1000);
    const HostSnapshot sa = a->snapshot(), sb = b->snapshot();
    double worst = 0, scale = 0;
    for (std::size_t k = 0; k < sa.x.size(); ++k) {
      worst = std::max(worst, std::fabs(sa.x[k] - sb.x[k]));
      scale = std::max(scale, std::fabs(sa.x[k]));
    }
    INFO("largest position difference " << worst << " m of " << scale << " m");
    CHECK(worst <= 1e-12 * scale);  // NO_SQUISH and the disc's update give the same spin to rounding
    const EnergyReport ea = a->energies(), eb = b->energies();
    CHECK(eb.kinetic() == Approx(ea.kinetic()).epsilon(1e-9));
    CHECK(eb.gravity_potential == Approx(ea.gravity_potential).epsilon(1e-12));
  }
}

namespace {
// Two-pebble clumps (2D or 3D) falling in a box: pebbles overlapping in each body, bodies touching at pebble pairs.
std::unique_ptr<IEngine> clump_bed(int D, int n) {
  ContactParams p = test::linear(2e4, 1e4, 0.2, 0.5);
  EngineConfig c = test::config(D, p, 2500.0);
  const int V = D - 1;
  c.gravity = {0, 0, 0};
  c.gravity[V] = -9.81;
  c.dt = 2e-5;
  c.local_damping = 0.05;
  std::array<double, 3> up{}, right{}, left{};
  up[V] = 1;
  right[0] = -1;
  left[0] = 1;
  std::array<double, 3> xr{};
  xr[0] = 0.06;
  c.walls = {test::plane({0, 0, 0}, up), test::plane({-0.06, 0, 0}, left), test::plane(xr, right)};
  if (D == 3) {  // a narrow box across: the bodies pile up
    c.walls.push_back(test::plane({0, -0.012, 0}, {0, 1, 0}));
    c.walls.push_back(test::plane({0, 0.012, 0}, {0, -1, 0}));
  }
  ParticleInput in;
  for (int b = 0; b < n; ++b) {
    const double r = 0.004, half = 0.003, ang = 0.7 * b;
    std::array<double, 3> X{};
    X[0] = -0.045 + 0.018 * (b % 6);
    X[V] = 0.01 + 0.016 * (b / 6);
    if (D == 3) X[1] = 0.002 * (b % 3);
    const double ux = std::cos(ang), uz = std::sin(ang);
    for (int s : {-1, 1}) {
      std::array<double, 3> xp = X;
      xp[0] += s * half * ux;
      xp[V] += s * half * uz;
      for (int d = 0; d < D; ++d) in.x.push_back(xp[d]);
      in.radius.push_back(r);
      in.body.push_back(b);
    }
    for (int d = 0; d < D; ++d) in.bodies.x.push_back(X[d]);
    for (int d = 0; d < D; ++d) in.bodies.v.push_back(d == 0 ? 0.02 * ((b % 5) - 2) : 0.0);
    const double m = 2 * 2500.0 * (D == 2 ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r);
    in.bodies.mass.push_back(m);
    const double Ia = (D == 2 ? 0.5 : 0.4) * m * r * r, Ib = Ia + m * half * half;  // about the axis, across it
    if (D == 2) {
      in.bodies.q.insert(in.bodies.q.end(), {ang, 0, 0, 0});
      in.bodies.w.push_back(1.0);
      in.bodies.inertia.insert(in.bodies.inertia.end(), {Ib, 0, 0});
    } else {  // principal axis 1 along the pebbles' line: a rotation by -ang about y takes body x to (cos, 0, sin)
      in.bodies.q.insert(in.bodies.q.end(), {std::cos(-ang / 2), 0, std::sin(-ang / 2), 0});
      in.bodies.w.insert(in.bodies.w.end(), {0.5, 1.0, 0.0});
      in.bodies.inertia.insert(in.bodies.inertia.end(), {Ia, Ib, Ib});
    }
  }
  auto e = test::engine(c);
  e->set_particles(in);
  return e;
}
}  // namespace

TEST_CASE("a clump bed: no pairs within a body, bitwise the same after re-sorts and after a restart", "[clump][body]") {
  for (int D : {2, 3}) {
    INFO(D << "D");
    auto a = clump_bed(D, 30), b = clump_bed(D, 30);
    a->run(1);
    const NeighborList nl = a->neighbor_list();
    const HostSnapshot s0 = a->snapshot();
    for (std::size_t k = 0; k < nl.id_i.size(); ++k) CHECK(s0.body[nl.id_i[k]] != s0.body[nl.id_j[k]]);
    b->run(1);
    for (int k = 0; k < 40; ++k) {
      a->run(250);
      b->run(250);
      b->force_rebuild(true);
    }
    CHECK(a->count_contacts() > (D == 2 ? 20 : 8));  // bodies touching at pebble pairs
    CHECK(a->state_hash() == b->state_hash());
    // a restart: the saved state continues bitwise
    const EngineState st = a->save_state();
    a->run(500);
    auto c = clump_bed(D, 30);
    c->load_state(st);
    c->run(500);
    CHECK(a->state_hash() == c->state_hash());
    const BodySnapshot ba = a->bodies(), bc = c->bodies();
    CHECK(ba.q == bc.q);
    CHECK(ba.w == bc.w);
    // the pebbles keep their places in their body: the distance of a body's two pebbles
    const HostSnapshot s = a->snapshot();
    for (int q = 0; q < 30; ++q) {
      double d2 = 0;
      for (int d = 0; d < D; ++d) d2 += (s.x[(2 * q + 1) * D + d] - s.x[2 * q * D + d]) * (s.x[(2 * q + 1) * D + d] - s.x[2 * q * D + d]);
      CHECK(std::sqrt(d2) == Approx(0.006).epsilon(1e-9));
    }
  }
}

TEST_CASE("a tilted two-pebble clump hitting a wall with one pebble: the rigid-body impulse solution for that contact's restitution",
          "[clump][body]") {
  const double k = 1e5, beta = 0.1, r = 0.005, h = 0.006, M = 0.01, v0 = 0.5, th = 20.0 * M_PI / 180.0;
  const double Ia = 0.4 * 0.5 * M * r * r, Ib = Ia + M * h * h;  // about the pebbles' line, across it
  ContactParams p = test::linear(k, k, beta, 0.0);
  p.beta_s = 0.0;  // frictionless and without a shear dashpot: the impulse is normal
  p.dashpot_mode = 0;
  EngineConfig c = test::config(3, p);
  c.walls = {test::plane({0, 0, 0}, {0, 0, 1})};
  c.dt = 2 * M_PI / std::sqrt(k / M) / 4000.0;
  const double z0 = h * std::sin(th) + r + 1e-4;  // the lower pebble 0.1 mm above the wall
  ParticleInput in;
  in.x = {-h * std::cos(th), 0.0, z0 - h * std::sin(th), h * std::cos(th), 0.0, z0 + h * std::sin(th)};
  in.radius = {r, r};
  in.body = {0, 0};
  in.bodies.x = {0, 0, z0};
  in.bodies.v = {0, 0, -v0};
  in.bodies.q = {std::cos(th / 2), 0, -std::sin(th / 2), 0};  // body axis 1 along the pebbles' line
  in.bodies.w = {0, 0, 0};
  in.bodies.mass = {M};
  in.bodies.inertia = {Ia, Ib, Ib};
  auto e = test::engine(c);
  e->set_particles(in);
  bool touched = false;
  BodySnapshot after;
  for (int s = 0; s < 40000; ++s) {
    e->run(1);
    const double zl = e->snapshot().x[2];
    if (zl < r) touched = true;
    if (touched && zl >= r) {
      after = e->bodies();
      break;
    }
  }
  REQUIRE(after.n == 1);
  // the contact point's normal motion: effective mass 1/m = 1/M + (h cos th)^2 / Ib; its dashpot (the pebble carries
  // the body's mass M) gives the damping ratio beta sqrt(M / m), so the contact's restitution e(beta sqrt(M / m))
  const double arm = h * std::cos(th), meff = 1.0 / (1.0 / M + arm * arm / Ib), zeta = beta * std::sqrt(M / meff);
  const double rest = std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)), J = (1 + rest) * v0 * meff;
  const double vz = -v0 + J / M, wy = arm * J / Ib;
  INFO("after the impact: v_z " << after.v[2] << " m/s (impulse solution " << vz << "), w_y " << after.w[1] << " rad/s (" << wy << ")");
  CHECK(after.v[2] + v0 == Approx(vz + v0).epsilon(0.02));  // the impulse J / M (v_z itself nearly cancels: -v0 + J / M)
  CHECK(std::fabs(after.v[2] - vz) < 0.02 * v0);
  CHECK(after.w[1] == Approx(wy).epsilon(0.02));
  CHECK(std::fabs(after.v[0]) < 1e-9);  // frictionless: no push along the wall
}

namespace {
// A two-disc clump (radius r, centres d apart) resting on a floor, gravity tilted by th: after 0.5 s, 0 at rest,
// 1 slid (down the slope by more than r / 5 with its angle kept), 2 tipped (turned by more than 0.2 rad).
int incline_outcome(double r, double d, double mu, double th) {
  ContactParams p = test::linear(1e5, 1e5, 0.3, mu);
  p.beta_s = 0.0;  // a shear dashpot would slow the sliding near its onset
  EngineConfig c = test::config(2, p, 2500.0);
  c.walls = {test::plane({0, 0, 0}, {0, 1, 0})};
  c.gravity = {0, -9.81, 0};
  double m, I;
  ball_mass_inertia(2, 2500.0, r, 1.0, m, I);
  const double M = 2 * m;
  c.dt = 0.2 * std::sqrt(M / 1e5);
  ParticleInput in;
  in.x = {-0.5 * d, r, 0.5 * d, r};
  in.radius = {r, r};
  in.body = {0, 0};
  in.bodies.x = {0, r};
  in.bodies.v = {0, 0};
  in.bodies.q = {0, 0, 0, 0};
  in.bodies.w = {0};
  in.bodies.mass = {M};
  in.bodies.inertia = {2 * (I + m * 0.25 * d * d), 0, 0};
  auto e = test::engine(c);
  e->set_particles(in);
  e->run(static_cast<long long>(0.05 / c.dt));  // settled on the level floor
  const BodySnapshot b0 = e->bodies();
  for (int k = 1; k <= 200; ++k) {  // tilted over 0.2 s: a sudden tilt would overshoot
    const double a = th * k / 200.0;
    e->set_gravity({9.81 * std::sin(a), -9.81 * std::cos(a), 0.0});
    e->run(static_cast<long long>(0.001 / c.dt));
  }
  e->run(static_cast<long long>(0.5 / c.dt));
  const BodySnapshot b = e->bodies();
  if (std::fabs(b.q[0] - b0.q[0]) > 0.2) return 2;
  return b.x[0] - b0.x[0] > 0.2 * r ? 1 : 0;
}

// The slope angle (degrees) where the clump starts to move, by bisection, and how it moves there.
std::pair<double, int> onset(double r, double d, double mu) {
  double lo = 0.0, hi = 60.0;
  int mode = incline_outcome(r, d, mu, hi * M_PI / 180.0);
  for (int k = 0; k < 9; ++k) {
    const double mid = 0.5 * (lo + hi);
    const int o = incline_outcome(r, d, mu, mid * M_PI / 180.0);
    if (o == 0) {
      lo = mid;
    } else {
      hi = mid;
      mode = o;
    }
  }
  return {0.5 * (lo + hi), mode};
}
}  // namespace

TEST_CASE("a two-disc clump on an incline slides at tan th = mu when mu < d / (2 r), else tips over its lower disc at tan th = d / (2 r)",
          "[clump][body]") {
  const double r = 0.005;
  const auto slide = onset(r, 2 * r, 0.3);  // d / (2 r) = 1 > mu
  INFO("slides at " << slide.first << " deg (atan 0.3 = " << std::atan(0.3) * 180 / M_PI << ")");
  CHECK(slide.second == 1);
  CHECK(std::fabs(slide.first - std::atan(0.3) * 180 / M_PI) < 0.5);
  const auto tip = onset(r, 1.2 * r, 1.0);  // d / (2 r) = 0.6 < mu
  INFO("tips at " << tip.first << " deg (atan 0.6 = " << std::atan(0.6) * 180 / M_PI << ")");
  CHECK(tip.second == 2);
  CHECK(std::fabs(tip.first - std::atan(0.6) * 180 / M_PI) < 0.5);
}

TEST_CASE("a settling clump bed closes its energy balance within 1 % with dashpots, friction and local damping on the bodies",
          "[clump][energy]") {
  for (int D : {2, 3}) {
    auto e = clump_bed(D, 30);
    e->run(1);
    const EnergyReport a = e->energies();
    e->run(20000);
    const EnergyReport b = e->energies();
    const double w_gravity = a.gravity_potential - b.gravity_potential;
    const double change = (b.kinetic() - a.kinetic()) + (b.elastic - a.elastic);
    const double lost = b.dissipated() - a.dissipated();
    INFO(D << "D: gravity work " << w_gravity << " J, change of kinetic + elastic " << change << " J, dissipated " << lost << " J (normal "
           << b.diss_normal << ", shear " << b.diss_shear << ", friction " << b.diss_friction << ", local " << b.diss_local << ")");
    CHECK(b.diss_local > 0);
    CHECK(b.diss_friction > 0);
    CHECK(change + lost == Approx(w_gravity).epsilon(0.01));
  }
}
