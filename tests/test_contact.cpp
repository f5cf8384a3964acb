// Normal impacts against analytic solutions: linear spring-dashpot restitution and contact duration
// (pairs and walls, 2D and 3D, several damping ratios), dashpot mode 3 against a finely integrated
// one-contact ODE, and Hertz's maximum overlap, force and duration.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/scene.hpp"
#include "helpers.hpp"

using namespace rd;

namespace {

struct Impact {
  double e = 0, duration = 0, max_overlap = 0, max_force = 0;
};

// Two equal particles approaching along x at +-v/2 (or one particle moving at v towards a wall at x = 0).
Impact collide(int dim, const ContactParams& p, bool wall, double radius, double v, double dt) {
  EngineConfig c = test::config(dim, p);
  c.dt = dt;
  c.skin = 0.5 * radius;
  if (wall) c.walls = {test::plane({0, 0, 0}, {1, 0, 0})};
  auto eng = test::engine(c);
  ParticleInput in;
  const int n = wall ? 1 : 2;
  in.x.assign(n * dim, 0.0);
  in.v.assign(n * dim, 0.0);
  in.radius.assign(n, radius);
  const double gap = 0.01 * radius;
  if (wall) {
    in.x[0] = radius + gap;
    in.v[0] = -v;
  } else {
    in.x[0] = -radius - gap / 2;
    in.x[dim] = radius + gap / 2;
    in.v[0] = v / 2;
    in.v[dim] = -v / 2;
  }
  eng->set_particles(in);
  Impact out;
  long long in_contact = 0;
  bool started = false;
  double v_prev = in.v[0];
  for (int s = 0; s < 10000000; ++s) {
    eng->run(1);
    const HostSnapshot h = eng->snapshot();
    // force on particle 0 from its velocity change over the step (the step-averaged contact force)
    out.max_force = std::max(out.max_force, h.mass[0] * std::fabs(h.v[0] - v_prev) / dt);
    v_prev = h.v[0];
    const double overlap = wall ? radius - h.x[0] : 2 * radius - (h.x[dim] - h.x[0]);
    if (overlap > 0) {
      started = true;
      ++in_contact;
      out.max_overlap = std::max(out.max_overlap, overlap);
    } else if (started) {
      const double vrel = wall ? h.v[0] : h.v[dim] - h.v[0];
      out.e = vrel / v;
      break;
    }
  }
  out.duration = in_contact * dt;
  return out;
}

}  // namespace

TEST_CASE("linear impact: restitution and duration match the analytic spring-dashpot (mode 0)", "[contact]") {
  const double R = 0.01, v = 0.5, kn = 1e5, rho = 2500;
  for (int dim : {2, 3}) {
    for (bool wall : {false, true}) {
      for (double beta : {0.0, 0.1, 0.3, 0.6}) {
        const double m = dim == 2 ? rho * M_PI * R * R : rho * 4.0 / 3.0 * M_PI * R * R * R;
        const double mc = wall ? m : m / 2;
        const double omega = std::sqrt(kn / mc);
        const double tc = M_PI / (omega * std::sqrt(1 - beta * beta));
        const Impact r = collide(dim, test::linear(kn, 0.0, beta), wall, R, v, tc / 2000);
        INFO("dim " << dim << " wall " << wall << " beta " << beta);
        CHECK(r.e == Approx(restitution_from_damping_ratio(beta)).epsilon(0.01));
        CHECK(r.duration == Approx(tc).epsilon(0.01));
      }
    }
  }
}

TEST_CASE("restitution input gives the damping ratio of seed 004 eq. 2 and measures back", "[contact]") {
  for (double e : {0.3, 0.5, 0.8}) {
    const double beta = damping_ratio_from_restitution(e);
    CHECK(restitution_from_damping_ratio(beta) == Approx(e).epsilon(1e-12));
    const Impact r = collide(3, test::linear(1e5, 0.0, beta), false, 0.01, 0.5, 1e-6);
    CHECK(r.e == Approx(e).epsilon(0.01));
  }
  // seed 004: COR 0.8 -> beta ~ 0.07
  CHECK(damping_ratio_from_restitution(0.8) == Approx(0.0708).epsilon(0.01));
}

TEST_CASE("dashpot mode 3 (no tension): restitution equals the clipped one-contact ODE", "[contact]") {
  const double R = 0.01, v = 0.5, kn = 1e5, rho = 2500;
  for (double beta : {0.2, 0.5, 0.8}) {
    ContactParams p = test::linear(kn, 0.0, beta);
    p.dashpot_mode = 3;
    const double m = rho * M_PI * R * R, mc = m / 2;
    const double c = 2 * beta * std::sqrt(mc * kn);
    // RK4 of mc x'' = -max(0, kn x + c x') from x = 0, x' = v until x returns to 0.
    double x = 0, u = v, h = 1e-8;
    auto acc = [&](double xx, double uu) { return -std::max(0.0, kn * xx + c * uu) / mc; };
    for (int s = 0; s < 100000000; ++s) {
      const double k1x = u, k1u = acc(x, u);
      const double k2x = u + 0.5 * h * k1u, k2u = acc(x + 0.5 * h * k1x, u + 0.5 * h * k1u);
      const double k3x = u + 0.5 * h * k2u, k3u = acc(x + 0.5 * h * k2x, u + 0.5 * h * k2u);
      const double k4x = u + h * k3u, k4u = acc(x + h * k3x, u + h * k3u);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      u += h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
      if (x <= 0 && s > 10) break;
    }
    const double e_ode = -u / v;
    const Impact r = collide(2, p, false, R, v, 5e-7);
    INFO("beta " << beta << " ODE e " << e_ode << " linear-formula e " << restitution_from_damping_ratio(beta));
    CHECK(r.e == Approx(e_ode).epsilon(0.01));
    CHECK(r.e > restitution_from_damping_ratio(beta));  // clipping the tensile dashpot force raises e
  }
}

TEST_CASE("Hertz impact: maximum overlap, force and duration match Hertz's solution", "[contact][hertz]") {
  const double R = 0.005, v = 1.0, E = 1e8, nu = 0.3, rho = 2500;
  ContactParams p;
  p.model = NormalModel::hertz_mindlin;
  p.e_eff = E / (2 * (1 - nu * nu));
  p.g_eff = E / (4 * (2 - nu) * (1 + nu));
  for (bool wall : {false, true}) {
    const double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
    const double mc = wall ? m : m / 2, reff = wall ? R : R / 2;
    const double dmax = std::pow(15 * mc * v * v / (16 * p.e_eff * std::sqrt(reff)), 0.4);
    const double fmax = 4.0 / 3.0 * p.e_eff * std::sqrt(reff) * std::pow(dmax, 1.5);
    // t_c = 2 dmax / v * int_0^1 (1 - x^2.5)^-1/2 dx = 2 dmax / v * B(0.4, 0.5) / 2.5
    const double tc = 2 * dmax / v * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9) / 2.5;
    const Impact r = collide(3, p, wall, R, v, tc / 3000);
    INFO("wall " << wall);
    CHECK(r.max_overlap == Approx(dmax).epsilon(0.01));
    CHECK(r.max_force == Approx(fmax).epsilon(0.01));
    CHECK(r.duration == Approx(tc).epsilon(0.01));
    CHECK(r.e == Approx(1.0).epsilon(0.005));  // undamped
  }
}
