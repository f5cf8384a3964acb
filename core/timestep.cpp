#include "core/timestep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/contact/hertz_mindlin.hpp"
#include "kernels/shape.hpp"

namespace rd {

namespace {

struct Body {
  double r, m, I;
  int mat;
  std::string what;
};

Body make_body(const EngineConfig& cfg, double r, int mat, const std::string& what) {
  const double rho = cfg.density[mat];
  Body b{r, 0, 0, mat, what};
  ball_mass_inertia(cfg.dim, rho, r, cfg.thickness, b.m, b.I);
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

}  // namespace

double stability_limit(double omega, double beta) { return 2.0 / omega * (std::sqrt(1.0 + beta * beta) - beta); }

TimestepReport estimate_timestep(const EngineConfig& cfg, double v_hertz) {
  TimestepReport rep;
  rep.hard_limit = rep.recommended = rep.seed004 = std::numeric_limits<double>::infinity();
  const bool rot = !cfg.rotation_locked;
  const int Z = cfg.dim == 2 ? 4 : 6;
  std::vector<Body> bodies;
  for (std::size_t b = 0; b < cfg.blocks.size(); ++b) {
    const auto& g = cfg.blocks[b];
    bodies.push_back(make_body(cfg, g.rmin(), g.material, fmt::format("particles[{}] r_min", b)));
    bodies.push_back(make_body(cfg, g.rmax(), g.material, fmt::format("particles[{}] r_max", b)));
  }
  auto consider = [&](const Body& a, const Body* c, int wall_mat, const std::string& label) {
    const int mb = c ? c->mat : wall_mat;
    const ContactParams& p = cfg.table[a.mat * cfg.nmat + mb];
    const double mc = c ? a.m * c->m / (a.m + c->m) : a.m;
    double kn, ks;
    stiffness(cfg, p, a.r, c ? c->r : 0.0, mc, v_hertz, kn, ks);
    const double bn = mode_damping(dashpot(p, true, kn, mc), kn, mc);
    const auto limit = stability_limit;
    double dt = limit(std::sqrt(kn / mc), bn);
    std::string mode = "normal";
    double bs = 0.0;
    if (ks > 0) {
      double inv = 1.0 / a.m + (c ? 1.0 / c->m : 0.0);
      if (rot) inv += a.r * a.r / a.I + (c ? c->r * c->r / c->I : 0.0);
      bs = mode_damping(dashpot(p, false, ks, mc), ks, 1.0 / inv);
      const double dts = limit(std::sqrt(ks * inv), bs);
      if (dts < dt) {
        dt = dts;
        mode = rot ? "tangential-rotational" : "tangential";
      }
    }
    if (dt < rep.hard_limit) {
      rep.hard_limit = dt;
      rep.limiting = fmt::format("{} against {} ({} mode)", a.what, label, mode);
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
  return rep;
}

}  // namespace rd
