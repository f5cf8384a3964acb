#include "core/timestep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/contact/hertz_mindlin.hpp"
#include "kernels/shape.hpp"

namespace rd {

namespace {

// One contact's side: a disc (sphere) of radius r, mass m and moment I, or a clump grain: template t at size d, m its
// mass and I its least principal moment.
struct Body {
  double r, m, I;
  int mat;
  std::string what;
  const ClumpTemplate* t = nullptr;
  double d = 0;
};

Body make_body(const EngineConfig& cfg, double r, int mat, const std::string& what) {
  const double rho = cfg.density[mat];
  Body b{r, 0, 0, mat, what};
  ball_mass_inertia(cfg.dim, rho, r, cfg.thickness, b.m, b.I);
  return b;
}

Body make_clump(const EngineConfig& cfg, const ClumpTemplate& t, double d, int mat, const std::string& what) {
  const double scale = cfg.density[mat] * (cfg.dim == 2 ? cfg.thickness : 1.0);
  const double imin = cfg.dim == 2 ? t.inertia[0] : std::min({t.inertia[0], t.inertia[1], t.inertia[2]});
  Body b{t.max_radius * d, scale * t.volume * std::pow(d, cfg.dim), scale * imin * std::pow(d, cfg.dim + 2), mat, what};
  b.t = &t;
  b.d = d;
  return b;
}

// Stiffnesses (normal, shear) of one contact, from the contact law's own functions; Hertz at the largest overlap
// of an elastic impact at speed v.
void stiffness(const EngineConfig& cfg, const ContactParams& p, double ri, double rj, double mc, double v, double& kn, double& ks) {
  if (p.model == NormalModel::hertz_mindlin) {
    const double reff = rj > 0 ? ri * rj / (ri + rj) : ri;
    const double dmax = std::pow(15.0 * mc * v * v / (16.0 * p.e_eff * std::sqrt(reff)), 0.4);
    kn = contact::hertz_normal(p, reff, mc, dmax, 0.0, ks).k_tangent;
    return;
  }
  double A, L;
  if (cfg.dim == 2) contact::modulus_geometry<2>(ri, rj, cfg.thickness, A, L);
  else contact::modulus_geometry<3>(ri, rj, cfg.thickness, A, L);
  contact::linear_stiffness(p, A, L, kn, ks);
}

// Dashpot coefficient (kg/s) of a contact of translational effective mass mc: the contact law's.
double dashpot(const ContactParams& p, bool normal, double k, double mc) { return contact::dashpot_coefficient(p, normal, k, mc); }
// Damping ratio of that dashpot on a mode of mass mode_mass: the tangential-rotational mode of two discs has a
// third of the translational effective mass, so beta_s acts there as sqrt(3) beta_s.
double mode_damping(double c, double k, double mode_mass) { return c / (2.0 * std::sqrt(k * mode_mass)); }
// Explicit integration of a damped oscillator is stable for dt < (2 / omega) (sqrt(1 + beta^2) - beta).
double damping_factor(double beta) { return std::sqrt(1.0 + beta * beta) - beta; }

// The highest mode (omega^2) of a clump (template t at size d, mass m, least principal moment I) pressed on a plane,
// each pebble touching at stiffness k_of(its radius), normal or tangential. 2D: exact over the states in which it
// rests on the plane (every direction in which two pebbles touch at once, and where one pebble's lever is largest or
// nil): the largest eigenvalue of M^-1/2 K M^-1/2, K the sum of k g g^T over the touching pebbles, g = (u, lever).
// 3D: the trace bound, every pebble touching at once with its largest lever.
template <class K> double clump_mode(const ClumpTemplate& t, double d, double m, double I, int dim, bool rot, bool tangential, K&& k_of) {
  const std::size_t n = t.radius.size();
  if (dim == 3) {
    double lam = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const auto& o = t.offset[j];
      const double lever = (std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) + (tangential ? t.radius[j] : 0.0)) * d;
      lam += k_of(t.radius[j] * d) * (1.0 / m + (rot ? lever * lever / I : 0.0));
    }
    return lam;
  }
  std::vector<double> k(n);
  for (std::size_t j = 0; j < n; ++j) k[j] = k_of(t.radius[j] * d);
  std::vector<Point2> dirs;
  for (std::size_t j = 0; j < n; ++j) {
    const double ox = t.offset[j][0], oy = t.offset[j][1], l = std::hypot(ox, oy);
    if (l > 0) {
      dirs.push_back({ox / l, oy / l});
      dirs.push_back({-oy / l, ox / l});
      dirs.push_back({oy / l, -ox / l});
    }
    for (std::size_t i = j + 1; i < n; ++i) {  // u with (o_i - o_j) . u = r_j - r_i: both touch
      const double ax = t.offset[i][0] - ox, ay = t.offset[i][1] - oy, a = std::hypot(ax, ay), c = t.radius[j] - t.radius[i];
      if (!(a > std::fabs(c))) continue;
      const double s = std::sqrt(1.0 - c * c / (a * a));
      for (int sg = -1; sg <= 1; sg += 2) dirs.push_back({c / (a * a) * ax - sg * s * ay / a, c / (a * a) * ay + sg * s * ax / a});
    }
  }
  if (dirs.empty()) dirs.push_back({0.0, -1.0});
  double best = 0;
  for (const auto& u : dirs) {
    double hmax = -1e300;
    for (std::size_t j = 0; j < n; ++j) hmax = std::max(hmax, t.offset[j][0] * u[0] + t.offset[j][1] * u[1] + t.radius[j]);
    double K3[3][3] = {};
    for (std::size_t j = 0; j < n; ++j) {
      if (t.offset[j][0] * u[0] + t.offset[j][1] * u[1] + t.radius[j] < hmax - 1e-9) continue;
      const Point2 f = tangential ? Point2{-u[1], u[0]} : u;  // the force's direction
      const double px = (t.offset[j][0] + (tangential ? t.radius[j] * u[0] : 0.0)) * d, py = (t.offset[j][1] + (tangential ? t.radius[j] * u[1] : 0.0)) * d;
      const double g[3] = {f[0] / std::sqrt(m), f[1] / std::sqrt(m), rot ? (px * f[1] - py * f[0]) / std::sqrt(I) : 0.0};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) K3[a][b] += k[j] * g[a] * g[b];
    }
    double l[3], E[3][3];
    symmetric_eigen3(K3, l, E);
    best = std::max({best, l[0], l[1], l[2]});
  }
  return best;
}

}  // namespace

double stability_limit(double omega, double beta) { return 2.0 / omega * (std::sqrt(1.0 + beta * beta) - beta); }

TimestepReport estimate_timestep(const EngineConfig& cfg, double v_hertz, const std::vector<BlockClumps>& clumps) {
  TimestepReport rep;
  rep.hard_limit = rep.recommended = rep.seed004 = std::numeric_limits<double>::infinity();
  const bool rot = !cfg.rotation_locked;
  const int Z = cfg.dim == 2 ? 4 : 6;
  // one mode of one contact: its single-contact limit dt
  auto candidate = [&](double dt, const std::string& limiting) {
    if (dt < rep.hard_limit) {
      rep.hard_limit = dt;
      rep.limiting = limiting;
    }
  };
  std::vector<Body> bodies;
  for (std::size_t b = 0; b < cfg.blocks.size(); ++b) {
    const auto& g = cfg.blocks[b];
    if (b < clumps.size()) {  // every template at the smallest and largest grain size
      for (const auto& c : clumps[b].templates)
        for (int big = 0; big < 2; ++big)
          bodies.push_back(make_clump(cfg, *c.t, big ? c.d_hi : c.d_lo, g.material, fmt::format("particles[{}] clump {} at d = {:.4g} m", b, c.t->name, big ? c.d_hi : c.d_lo)));
      if (!clumps[b].discs) continue;
    }
    bodies.push_back(make_body(cfg, g.rmin(), g.material, fmt::format("particles[{}] r_min", b)));
    bodies.push_back(make_body(cfg, g.rmax(), g.material, fmt::format("particles[{}] r_max", b)));
  }
  // A pair with a clump: the highest mode of each side (clump_mode) at the pair's stiffnesses, added (the pair's
  // relative motion), for each pebble radius the partner may touch with (a clump partner's least and largest).
  auto consider_clump = [&](const Body& a, const Body* c, int wall_mat, const std::string& label) {
    const int mb = c ? c->mat : wall_mat;
    const ContactParams& p = cfg.table[a.mat * cfg.nmat + mb];
    const double mc = c ? a.m * c->m / (a.m + c->m) : a.m;  // the contact law's m_c: pebbles carry their body's mass
    auto radii = [](const Body* b) { return !b ? std::vector<double>{0.0} : b->t ? std::vector<double>{b->t->min_radius * b->d, b->t->max_radius * b->d} : std::vector<double>{b->r}; };
    for (double ra : radii(&a))
      for (double rc : radii(c)) {
        // side x's stiffness per pebble against a partner pebble (disc) of radius rp
        auto side = [&](const Body& x, double rp, bool tangential, double& kmax) {
          auto k_of = [&](double r) {
            double kn, ks;
            stiffness(cfg, p, r, rp, mc, v_hertz, kn, ks);
            kmax = std::max(kmax, tangential ? ks : kn);
            return tangential ? ks : kn;
          };
          if (!x.t) {
            const double k = k_of(x.r);
            return tangential ? k * (1.0 / x.m + (rot ? x.r * x.r / x.I : 0.0)) : k / x.m;
          }
          return clump_mode(*x.t, x.d, x.m, x.I, cfg.dim, rot, tangential, k_of);
        };
        for (int tang = 0; tang < 2; ++tang) {
          double kmax = 0;
          const double lam = side(a, rc, tang, kmax) + (c ? side(*c, ra, tang, kmax) : 0.0);
          if (!(kmax > 0) || !(lam > 0)) continue;
          // the dashpot's damping ratio on that mode: c / k sqrt(lambda) / 2 (flat on a wall: sqrt(2) beta, issue 14)
          const double beta = dashpot(p, !tang, kmax, mc) / kmax * std::sqrt(lam) / 2.0;
          const double dt = stability_limit(std::sqrt(lam), beta);
          candidate(dt, fmt::format("{} against {} ({} mode)", a.what, label, tang ? "tangential-rotational" : "normal"));
          // PFC's per-body rule over Z contacts: translation sqrt(m / Z k), rotation sqrt(I / Z k d^2), d the largest
          // lever arm of a contact point (the bounding radius)
          const double lever = a.t ? a.t->bounding_radius * a.d : a.r;
          double rec = std::sqrt(a.m / (Z * kmax));
          if (rot && (a.t || tang)) rec = std::min(rec, std::sqrt(a.I / (Z * kmax * lever * lever)));
          rep.recommended = std::min(rep.recommended, rec * damping_factor(beta));
          if (!tang) rep.seed004 = std::min(rep.seed004, 0.9 * 0.2 * M_PI * std::sqrt(a.m / kmax));
        }
      }
  };
  auto consider = [&](const Body& a, const Body* c, int wall_mat, const std::string& label) {
    if (a.t || (c && c->t)) return consider_clump(a, c, wall_mat, label);
    const int mb = c ? c->mat : wall_mat;
    const ContactParams& p = cfg.table[a.mat * cfg.nmat + mb];
    const double mc = c ? a.m * c->m / (a.m + c->m) : a.m;
    double kn, ks;
    stiffness(cfg, p, a.r, c ? c->r : 0.0, mc, v_hertz, kn, ks);
    const double bn = mode_damping(dashpot(p, true, kn, mc), kn, mc);
    const auto limit = stability_limit;
    candidate(limit(std::sqrt(kn / mc), bn), fmt::format("{} against {} (normal mode)", a.what, label));
    double bs = 0.0;
    if (ks > 0) {
      double inv = 1.0 / a.m + (c ? 1.0 / c->m : 0.0);
      if (rot) inv += a.r * a.r / a.I + (c ? c->r * c->r / c->I : 0.0);
      bs = mode_damping(dashpot(p, false, ks, mc), ks, 1.0 / inv);
      candidate(limit(std::sqrt(ks * inv), bs), fmt::format("{} against {} ({} mode)", a.what, label, rot ? "tangential-rotational" : "tangential"));
    }
    // PFC per-body rule with Z such contacts (for a packing, whose highest mode lies above a single pair's), with
    // the dashpots' explicit-integration factor: heavily damped beds (seed 002's beta 0.7) need it
    double rec = std::sqrt(a.m / (Z * kn)) * damping_factor(bn);
    if (ks > 0) rec = std::min(rec, std::sqrt(rot ? a.I / (Z * ks * a.r * a.r) : a.m / (Z * ks)) * damping_factor(bs));
    rep.recommended = std::min(rep.recommended, rec);
    rep.seed004 = std::min(rep.seed004, 0.9 * 0.2 * M_PI * std::sqrt(a.m / kn));
  };
  for (const auto& a : bodies) {
    for (const auto& c : bodies) consider(a, &c, -1, c.what);
    for (std::size_t w = 0; w < cfg.walls.size(); ++w) consider(a, nullptr, cfg.walls[w].material, fmt::format("wall[{}]", w));
  }
  rep.bed_limit = kDenseBedFactor * rep.hard_limit;
  return rep;
}

}  // namespace rd
