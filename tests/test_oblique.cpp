// Oblique impact on a plane in the gross-sliding regime (Chung & Ooi 2011 test 4's analytic limit; Maw et al.):
// a ball hitting at angle theta from the normal with tan theta > 3.5 mu (1 + e) (spheres; discs 3 mu (1 + e))
// slides during the whole contact, so the friction impulse is mu times the normal impulse (1 + e) m v_n:
//   v_t' = v_t - mu (1 + e) v_n,   omega' R = 2.5 mu (1 + e) v_n (spheres, I = 2/5 m R^2; discs 2 mu (1 + e) v_n).
// e is the run's own normal restitution. Linear and Hertz-Mindlin laws, shear dashpot off (it would add to the
// Coulomb force while sliding). Plus direct unit tests of the contact-law functions.
#include <catch2/catch.hpp>
#include <cmath>

#include "helpers.hpp"
#include "kernels/contact/contact.hpp"

using namespace rd;

namespace {

struct Rebound {
  double vn = 0, vt = 0, omega = 0;  // after the impact: normal (away from the wall), tangential, spin
};

// A ball of radius R falls on the plane y = 0 (2D) / z = 0 (3D) with normal speed vn and tangential speed vt
// along x; returns its velocities once it has left the wall.
Rebound impact(int dim, const ContactParams& p, double R, double vn, double vt, double dt) {
  EngineConfig c = test::config(dim, p);
  c.dt = dt;
  c.skin = 0.5 * R;
  if (dim == 2) c.thickness = 1e-3;  // a disc of about a sphere's mass: the same overlap scale, delta / R ~ 1e-3
  const int V = dim - 1;
  std::array<double, 3> normal{0, 0, 0};
  normal[V] = 1.0;
  c.walls = {test::plane({0, 0, 0}, normal)};
  auto e = test::engine(c);
  ParticleInput in;
  in.x.assign(dim, 0.0);
  in.v.assign(dim, 0.0);
  in.x[V] = R * (1.0 + 1e-4);
  in.v[0] = vt;
  in.v[V] = -vn;
  in.radius = {R};
  e->set_particles(in);
  bool touched = false;
  for (int chunk = 0; chunk < 100000; ++chunk) {
    e->run(20);
    const HostSnapshot h = e->snapshot();
    const bool contact = h.x[V] < R;
    touched = touched || contact;
    if (touched && !contact && h.v[V] > 0.0) {
      // spin about the axis normal to the plane of motion: z in 2D, y in 3D (x along, z up: omega_y > 0 backspins)
      const double w = dim == 2 ? h.w[0] : h.w[1];
      return {h.v[V], h.v[0], w};
    }
  }
  FAIL("the ball did not leave the wall");
  return {};
}

void check_gross_sliding(int dim, const ContactParams& p, double R, double dt, const char* law) {
  const double v = 3.9;  // m/s, Kharaz et al. (2001)
  const double mu = p.mu;
  // first the normal restitution of this law at this speed (frictionless run)
  ContactParams frictionless = p;
  frictionless.mu = 0.0;
  const double vn_probe = 0.7;
  const double e_n = impact(dim, frictionless, R, vn_probe, 0.0, dt).vn / vn_probe;
  const double factor = dim == 2 ? 3.0 : 3.5;  // gross-sliding threshold of tan(theta) over mu (1 + e)
  const double tan_theta = 2.0 * factor * mu * (1.0 + e_n);
  const double theta = std::atan(tan_theta);
  const double vn = v * std::cos(theta), vt = v * std::sin(theta);
  const Rebound r = impact(dim, p, R, vn, vt, dt);
  const double e = r.vn / vn;  // the run's own restitution
  const double vt_expected = vt - mu * (1.0 + e) * vn;
  const double spin_expected = (dim == 2 ? 2.0 : 2.5) * mu * (1.0 + e) * vn;
  // 2D: omega_z of a disc sliding along +x on a floor below turns it clockwise (negative); 3D: omega_y positive
  const double spin = (dim == 2 ? -1.0 : 1.0) * r.omega * R;
  INFO(law << " " << dim << "D: theta " << theta * 180 / M_PI << " deg, e " << e << " (frictionless " << e_n << "), v_t' " << r.vt
           << " (expected " << vt_expected << "), omega' R " << spin << " (expected " << spin_expected << ")");
  CHECK(e > 0.3);
  CHECK(e < 1.0);
  CHECK(e == Approx(e_n).epsilon(0.01));  // sliding friction leaves the normal impact alone
  CHECK(r.vt == Approx(vt_expected).epsilon(0.01));
  CHECK(spin == Approx(spin_expected).epsilon(0.01));
}

}  // namespace

TEST_CASE("oblique impact in gross sliding: v_t' = v_t - mu (1 + e) v_n and the spin, linear law", "[contact][oblique]") {
  ContactParams p = test::linear(1e6, 1e6, 0.15, 0.3);
  p.beta_s = 0.0;
  check_gross_sliding(3, p, 2.5e-3, 2e-8, "linear");
  check_gross_sliding(2, p, 2.5e-3, 2e-8, "linear");
}

TEST_CASE("oblique impact in gross sliding: v_t' = v_t - mu (1 + e) v_n and the spin, Hertz-Mindlin", "[contact][oblique][hertz]") {
  ContactParams p;
  p.model = NormalModel::hertz_mindlin;
  p.e_eff = 2e10;
  p.g_eff = 0.8e10;
  p.beta_n = 0.15;
  p.beta_s = 0.0;
  p.mu = 0.092;  // Kharaz et al.'s alumina on an anvil
  check_gross_sliding(3, p, 2.5e-3, 5e-9, "Hertz-Mindlin");
}

TEST_CASE("contact-law functions: spring rotation into the contact plane, Coulomb cap, rolling cap", "[contact][law]") {
  using contact::rolling_spring;
  using contact::rotate_into_plane;
  using contact::shear_spring;
  // a stored shear vector with a normal component is turned into the plane, keeping its length
  const Vec<3> n{{0.0, 0.0, 1.0}};
  const Vec<3> s{{3.0, 0.0, 4.0}};
  const Vec<3> r = rotate_into_plane(s, n);
  CHECK(r[2] == Approx(0.0).margin(1e-15));
  CHECK(norm(r) == Approx(5.0).epsilon(1e-14));
  CHECK(r[0] == Approx(5.0).epsilon(1e-14));
  // a spring entirely along the new normal cannot be turned: it is dropped
  CHECK(norm(rotate_into_plane(Vec<3>{{0.0, 0.0, 2.0}}, n)) == 0.0);

  ContactParams p = test::linear(1e5, 2e5, 0.0, 0.5);
  // below the limit: F = old + k_s v_t dt, stored energy F^2 / (2 k_s), no slip loss
  const double dt = 1e-4, ks = 2e5;
  const Vec<3> vt{{0.1, 0.0, 0.0}};
  auto a = shear_spring<3>(p, Vec<3>::zero(), n, vt, ks, 1.0, 100.0, dt, true);
  CHECK(!a.sliding);
  CHECK(a.spring[0] == Approx(ks * 0.1 * dt));
  CHECK(a.energy == Approx(a.spring[0] * a.spring[0] / (2 * ks)));
  CHECK(a.slip_loss == 0.0);
  // above: capped at the limit along the trial direction; the loss is the work put in minus the stored change
  const Vec<3> old{{0.0, 1.5, 0.0}};
  auto b = shear_spring<3>(p, old, n, vt, ks, 1.0, 2.0, dt, true);
  CHECK(b.sliding);
  CHECK(norm(b.spring) == Approx(2.0).epsilon(1e-14));
  const Vec<3> trial = old + (ks * dt) * vt;
  CHECK(b.spring[0] / b.spring[1] == Approx(trial[0] / trial[1]).epsilon(1e-14));
  const double work = 0.5 * dot(old + b.spring, (ks * dt) * vt) / ks;  // mean force times the spring's stretch
  CHECK(b.slip_loss == Approx(work - (norm2(b.spring) - norm2(old)) / (2 * ks)).epsilon(1e-12));
  CHECK(b.slip_loss > 0.0);

  // rolling spring (2D): k_r = k_s R^2 on the bend rotation, capped at mu_r R F_n
  const double rbar = 0.01, fn = 10.0, mu_r = 0.2;
  const Vec<2> n2{{0.0, 1.0}};
  auto c = rolling_spring<2, 1>(Vec<1>::zero(), n2, Vec<1>{{0.5}}, ks, rbar, mu_r, fn, dt, true);
  CHECK(c.moment[0] == Approx(ks * rbar * rbar * 0.5 * dt));
  CHECK(c.slip_loss == 0.0);
  auto d = rolling_spring<2, 1>(Vec<1>{{0.019}}, n2, Vec<1>{{5.0}}, ks, rbar, mu_r, fn, dt, true);
  CHECK(d.moment[0] == Approx(mu_r * rbar * fn).epsilon(1e-14));
  CHECK(d.slip_loss > 0.0);
}

TEST_CASE("Hertz-Mindlin dashpots: both 2 sqrt(5/6) beta sqrt(k m*) (Tsuji et al. 1992)", "[contact][hertz]") {
  ContactParams p;
  p.model = NormalModel::hertz_mindlin;
  p.beta_n = 0.3;
  p.beta_s = 0.2;
  const double k = 4e6, m = 0.01;
  CHECK(contact::dashpot_coefficient(p, true, k, m) == Approx(2.0 * std::sqrt(5.0 / 6.0) * 0.3 * std::sqrt(k * m)).epsilon(1e-15));
  CHECK(contact::dashpot_coefficient(p, false, k, m) == Approx(2.0 * std::sqrt(5.0 / 6.0) * 0.2 * std::sqrt(k * m)).epsilon(1e-15));
  p.model = NormalModel::linear;
  CHECK(contact::dashpot_coefficient(p, false, k, m) == Approx(2.0 * 0.2 * std::sqrt(k * m)).epsilon(1e-15));
}
