// Linear parallel bonds between polygons (issue 16 item 3; kernels/contact/parallel_bond.hpp): a bonded pair breaks
// in tension, shear and bending at its strengths; the bond keeps the shared edge's normal and midpoint; a bonded
// cantilever of rigid blocks deflects and rings as the discrete rigid-link model and Euler-Bernoulli theory say;
// its energy is kept; a saved state continues bitwise.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/clump.hpp"
#include "helpers.hpp"

namespace rd {
namespace {

constexpr int K = 2 * kMaxPolygonVertices;

// An axis-aligned block [x0, x1] x [y0, y1] as a polygon particle.
void add_block(ParticleInput& in, double x0, double y0, double x1, double y1, unsigned flags = 0, double vx = 0, double vy = 0, double w = 0) {
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
  in.x.insert(in.x.end(), {cx, cy});
  in.v.insert(in.v.end(), {vx, vy});
  in.w.push_back(w);
  in.radius.push_back(0.0);
  in.flags.push_back(flags);
  in.nvert.push_back(4);
  in.angle.push_back(0.0);
  const double v[8] = {-hx, -hy, hx, -hy, hx, hy, -hx, hy};
  for (int k = 0; k < K; ++k) in.vertices.push_back(k < 8 ? v[k] : 0.0);
}

// Seed 000 Table 6's bond on a shared edge of length 2 r: k_n = k_s = 1e9 / (2 r) Pa/m, 2 MPa both.
BondSpec bond(long long i, long long j, double px, double py, double nx, double ny, double r) {
  BondSpec b;
  b.id_i = i;
  b.id_j = j;
  b.point[0] = px;
  b.point[1] = py;
  b.normal[0] = nx;
  b.normal[1] = ny;
  b.half_width = r;
  b.kn = b.ks = 1e9 / (2 * r);
  b.tensile = b.cohesion = 2e6;
  b.tan_phi = 0.0;
  b.beta_m = 1.0;
  return b;
}

EngineConfig config(double kn_contact = 1e9, double beta = 0.0) {
  EngineConfig c = test::config(2, test::linear(kn_contact, kn_contact, beta, 0.5), 2720);
  c.dt = 1e-6;
  c.skin = 5e-3;
  c.domain_lo = {-2, -2, -2};
  c.domain_hi = {2, 2, 2};
  return c;
}

struct Pulled {
  double max_fn = 0, max_fs = 0, max_m = 0;
  int state = 0;
  double broke_at = -1;
  BondSnapshot before;  // the last snapshot before it broke
};
Pulled pull(const EngineConfig& c, const ParticleInput& in, long long steps) {
  auto e = test::engine(c);
  e->set_particles(in);
  e->run(0);
  Pulled p;
  for (long long s = 0; s < steps; ++s) {
    e->run(1);
    const BondSnapshot b = e->bond_snapshot();
    if (b.state[0] != 0) {
      p.state = b.state[0];
      p.broke_at = b.broke_at[0];
      break;
    }
    p.max_fn = std::max(p.max_fn, b.normal_force[0]);
    p.max_fs = std::max(p.max_fs, std::hypot(b.shear_force[0], b.shear_force[1]));
    p.max_m = std::max(p.max_m, std::fabs(b.moment[0]));
    p.before = b;
  }
  return p;
}

}  // namespace

TEST_CASE("bonds: a bonded pair breaks at its strength times its section (tension, shear, bending)", "[bond]") {
  const double r = 0.05, A = 2 * r, I = 2.0 / 3.0 * r * r * r, sigma = 2e6;
  const unsigned fixed = kFlagFixed | kFlagNoRotation;
  SECTION("pulled apart: tension at sigma_c A, the edge's normal and midpoint kept") {
    ParticleInput in;
    add_block(in, -0.1, -r, 0.0, r, fixed);
    add_block(in, 0.0, -r, 0.1, r, fixed, 0.01, 0.0);
    in.bonds = {bond(0, 1, 0.0, 0.0, 1.0, 0.0, r)};
    const Pulled p = pull(config(), in, 40000);
    CHECK(p.state == kBondTension);
    CHECK(p.max_fn == Approx(sigma * A).epsilon(0.01));
    CHECK(p.max_fs < 1e-9 * p.max_fn);
    // the bond's centre is the middle of the two blocks' shared-edge midpoints, its normal the edge's
    CHECK(p.before.point[0] == Approx(0.5 * 0.01 * p.before.time).margin(1e-12));
    CHECK(std::fabs(p.before.point[1]) < 1e-12);
    CHECK(p.before.normal[0] == Approx(1.0).epsilon(1e-12));
  }
  SECTION("sheared: shear at c A") {
    ParticleInput in;
    add_block(in, -0.1, -r, 0.0, r, fixed);
    add_block(in, 0.0, -r, 0.1, r, fixed, 0.0, 0.01);
    in.bonds = {bond(0, 1, 0.0, 0.0, 1.0, 0.0, r)};
    const Pulled p = pull(config(), in, 40000);
    CHECK(p.state == kBondShear);
    CHECK(p.max_fs == Approx(sigma * A).epsilon(0.01));
    CHECK(std::fabs(p.before.normal_force[0]) < 1e-6 * p.max_fs);
  }
  SECTION("bent: tension at the edge when the moment reaches sigma_c I / R_b") {
    ParticleInput in;
    add_block(in, -0.1, -r, 0.0, r, fixed);
    add_block(in, 0.0, -r, 0.1, r, 0, 0.0, 20.0 * 0.05, 20.0);  // free, turning about the bond's centre
    in.bonds = {bond(0, 1, 0.0, 0.0, 1.0, 0.0, r)};
    const Pulled p = pull(config(1.0), in, 40000);  // (a soft contact: the bond alone resists)
    CHECK(p.state == kBondTension);
    // at the break: sigma = F_n / A + M R / I = sigma_c
    const double at_break = p.before.normal_force[0] / A + std::fabs(p.before.moment[0]) * r / I;
    CHECK(at_break == Approx(sigma).epsilon(0.01));
    CHECK(p.max_m > 0.5 * sigma * I / r);
  }
}

TEST_CASE("bonds: a break releases the bond's strain energy into its own channel", "[bond][energy]") {
  const double r = 0.05;
  for (double spin : {8.0, 60.0}) {  // thrown off sideways and turning: broken by the pull, or by the bending
    const double vx = spin > 10 ? 0.2 : 3.0;
    ParticleInput in;
    add_block(in, -0.1, -r, 0.0, r, kFlagFixed | kFlagNoRotation);
    add_block(in, 0.0, -r, 0.1, r, 0, vx, 1.0, spin);
    in.bonds = {bond(0, 1, 0.0, 0.0, 1.0, 0.0, r)};
    in.bonds[0].tensile = in.bonds[0].cohesion = 5e5;
    auto e = test::engine(config(1.0));  // (a soft contact, no dashpot: the bond alone holds energy)
    e->set_particles(in);
    e->run(0);
    const EnergyReport r0 = e->energies();
    e->run(20000);
    const EnergyReport r1 = e->energies();
 INFO("spin " << spin << ": kinetic " << r0.kinetic() << " J before, " << r1.kinetic() << " J after, released " << r1.diss_bond << " J");
    REQUIRE(e->bond_snapshot().state[0] != kBondIntact);
    CHECK(r1.elastic == Approx(0.0).margin(1e-6 * r0.kinetic()));  // (what is left: the soft contact)
    CHECK(r1.diss_bond > 1e-3 * r0.kinetic());
    CHECK(r1.kinetic() + r1.diss_bond == Approx(r0.kinetic()).epsilon(1e-3));
  }
}

TEST_CASE("bonds: the bond's normal and centre follow the shared edge under bending and shear", "[bond]") {
  const double r = 0.05;
  ParticleInput in;
  add_block(in, -0.1, -r, 0.0, r, kFlagFixed | kFlagNoRotation);
  add_block(in, 0.0, -r, 0.1, r, 0, 0.0, 0.3, 1.5);
  in.bonds = {bond(0, 1, 0.0, 0.0, 1.0, 0.0, r)};
  BondSpec& b = in.bonds[0];
  b.tensile = b.cohesion = 1e12;  // unbreakable here
  auto e = test::engine(config(1.0));
  e->set_particles(in);
  for (int s = 0; s < 20; ++s) {
    e->run(500);
    const HostSnapshot sn = e->snapshot();
    const BondSnapshot bs = e->bond_snapshot();
    // block 1's left edge: its vertices 0 and 3 (world); block 0's right edge: x = 0, y in [-r, r]
    const double* v = &sn.vertices[K];
    const double mx = 0.5 * (v[0] + v[6]), my = 0.5 * (v[1] + v[7]);
    const double ex = v[6] - v[0], ey = v[7] - v[1], el = std::hypot(ex, ey);
    // the normal: the mean of the two edges' normals; the centre: the mean of their midpoints
    const double nx = 1.0 + ey / el, ny = -ex / el, nl = std::hypot(nx, ny);
    CHECK(bs.point[0] == Approx(0.5 * mx).margin(1e-12));
    CHECK(bs.point[1] == Approx(0.5 * my).margin(1e-12));
    CHECK(bs.normal[0] == Approx(nx / nl).margin(1e-12));
    CHECK(bs.normal[1] == Approx(ny / nl).margin(1e-12));
  }
  CHECK(std::fabs(e->snapshot().angle[1]) > 1e-6);  // it did bend
}

namespace {

// The discrete rigid-link model of a cantilever of n square blocks of side a (block 0 clamped): per free block its
// vertical displacement and turn; per joint a rotational spring kr and a shear spring ks at the joint's centre.
struct Cantilever {
  Eigen::MatrixXd K, M;
  Eigen::VectorXd F;  // gravity loads
};
Cantilever discrete(int n, double a, double m, double J, double kr, double ks, double g) {
  const int dof = 2 * (n - 1);
  Cantilever c{Eigen::MatrixXd::Zero(dof, dof), Eigen::MatrixXd::Zero(dof, dof), Eigen::VectorXd::Zero(dof)};
  // joint j between blocks j - 1 and j: relative turn th_j - th_{j-1}; relative slip at the joint
  // (y_j - a/2 th_j) - (y_{j-1} + a/2 th_{j-1}); block 0 has y = th = 0
  for (int j = 1; j < n; ++j) {
    Eigen::VectorXd turn = Eigen::VectorXd::Zero(dof), slip = Eigen::VectorXd::Zero(dof);
    const int q = 2 * (j - 1), p = 2 * (j - 2);
    turn(q + 1) = 1.0;
    slip(q) = 1.0;
    slip(q + 1) = -a / 2;
    if (j >= 2) {
      turn(p + 1) = -1.0;
      slip(p) = -1.0;
      slip(p + 1) = -a / 2;
    }
    c.K += kr * turn * turn.transpose() + ks * slip * slip.transpose();
  }
  for (int j = 1; j < n; ++j) {
    c.M(2 * (j - 1), 2 * (j - 1)) = m;
    c.M(2 * (j - 1) + 1, 2 * (j - 1) + 1) = J;
    c.F(2 * (j - 1)) = -m * g;
  }
  return c;
}

}  // namespace

TEST_CASE("bonds: a bonded cantilever deflects and rings as the rigid-link model and Euler-Bernoulli say", "[bond]") {
  const double a = 0.1, r = a / 2, rho = 2720, g = 9.81;
  const double kbar = 1e9 / (2 * r);  // Table 6: a tip deflection of a few mm for a 1 m beam
  const double A = 2 * r, I = 2.0 / 3.0 * r * r * r, m = rho * a * a, J = m * a * a / 6;
  for (int n : {5, 11}) {
    EngineConfig c = config(1.0);  // a soft contact: the bonds alone carry
    c.dt = 2e-5;
    ParticleInput in;
    for (int k = 0; k < n; ++k) add_block(in, (k - 0.5) * a, -r, (k + 0.5) * a, r, k == 0 ? kFlagFixed | kFlagNoRotation : 0u);
    for (int k = 1; k < n; ++k) {
      in.bonds.push_back(bond(k - 1, k, (k - 0.5) * a, 0.0, 1.0, 0.0, r));
      in.bonds.back().kn = in.bonds.back().ks = kbar;
      in.bonds.back().tensile = in.bonds.back().cohesion = 1e12;
    }
    const Cantilever d = discrete(n, a, m, J, kbar * I, kbar * A, g);
    const Eigen::VectorXd u = d.K.ldlt().solve(d.F);
    const double tip = u(2 * (n - 2));
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(d.K, d.M);
    const double f1 = std::sqrt(es.eigenvalues()(0)) / (2 * M_PI);
    SECTION("static deflection under its weight, n = " + std::to_string(n)) {
      EngineConfig cs = c;
      cs.gravity = {0, -g, 0};
      cs.local_damping = 0.7;
      auto e = test::engine(cs);
      e->set_particles(in);
      e->run(static_cast<long long>(1.5 / cs.dt));
      const double y = e->snapshot().x[2 * (n - 1) + 1];
      INFO("tip " << y << " m, discrete model " << tip << " m");
      CHECK(y == Approx(tip).epsilon(0.01));
      if (n >= 10) {
        // Euler-Bernoulli with EI = k_n I L_link, clamped at the fixed block's centre (the joints' springs each stand
        // for a link's length about them), each block's weight at its centre x_k = k a: the tip, at L = (n - 1) a,
        // goes down by sum P x_k^2 (3 L - x_k) / (6 EI)
        const double EI = kbar * I * a, L = (n - 1) * a;
        double eb = 0.0;
        for (int k = 1; k < n; ++k) eb -= m * g * (k * a) * (k * a) * (3 * L - k * a) / (6 * EI);
        INFO("Euler-Bernoulli " << eb << " m");
        CHECK(y == Approx(eb).epsilon(0.05));
      }
    }
    SECTION("first natural frequency, n = " + std::to_string(n)) {
      // started straight with the first mode's velocities (the discrete model's): the tip's displacement changes
      // sign twice a period
      const Eigen::VectorXd mode = es.eigenvectors().col(0);
      const double scale = 0.01 / std::fabs(mode(2 * (n - 2)));  // 1 cm/s at the tip
      ParticleInput in1 = in;
      for (int k = 1; k < n; ++k) {
        in1.v[2 * k + 1] = scale * mode(2 * (k - 1));
        in1.w[k] = scale * mode(2 * (k - 1) + 1);
      }
      auto e = test::engine(c);
      e->set_particles(in1);
      const double period = 1.0 / f1;
      std::vector<double> crossings;
      double prev = 0.0;
      const long long every = 5, steps = static_cast<long long>(6 * period / c.dt);
      for (long long s = 0; s < steps; s += every) {
        e->run(every);
        const double y = e->snapshot().x[2 * (n - 1) + 1];
        if (s > 0 && (prev < 0) != (y < 0)) crossings.push_back(e->time());
        prev = y;
      }
      REQUIRE(crossings.size() >= 6);
      const double measured = (crossings.size() - 1) / (2 * (crossings.back() - crossings.front()));
      INFO("measured " << measured << " Hz, discrete model " << f1 << " Hz");
      CHECK(measured == Approx(f1).epsilon(0.02));
      // no dashpot: the bonds' strain energy and the motion keep the total
      const EnergyReport er = e->energies();
      CHECK(er.dissipated() < 1e-9 * (er.kinetic() + er.elastic));
    }
  }
}

TEST_CASE("bonds: a saved state with bonds breaking continues bitwise", "[bond][restart]") {
  const double r = 0.05;
  EngineConfig c = config(1e9, 0.2);
  c.gravity = {0, -9.81, 0};
  c.dt = 1e-5;
  c.walls = {test::plane({0, -0.06, 0}, {0, 1, 0})};
  ParticleInput in;
  // a bonded row of four blocks thrown onto a floor, one end faster: the bonds break
  for (int k = 0; k < 4; ++k) add_block(in, (k - 0.5) * 0.1 - 0.15, -r, (k + 0.5) * 0.1 - 0.15, r, 0, 0.0, k == 0 ? -4.0 : -3.0);
  for (int k = 1; k < 4; ++k) in.bonds.push_back(bond(k - 1, k, (k - 0.5) * 0.1 - 0.15, 0.0, 1.0, 0.0, r));
  auto a = test::engine(c);
  a->set_particles(in);
  a->run(300);
  const EngineState st = a->save_state();
  a->run(3000);
  auto b = test::engine(c);
  b->load_state(st);
  b->run(3000);
  CHECK(a->state_hash() == b->state_hash());
  const BondSnapshot ba = a->bond_snapshot(), bb = b->bond_snapshot();
  CHECK(ba.state == bb.state);
  CHECK(ba.normal_force == bb.normal_force);
  int broken = 0;
  for (int s : ba.state) broken += s != 0;
  CHECK(broken >= 1);
  CHECK(a->energies().diss_bond > 0.0);
}

}  // namespace rd
