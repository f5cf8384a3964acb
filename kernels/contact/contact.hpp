// One contact (particle-particle or particle-wall) evaluated with the laws of this folder, switched by the
// kernel's compile-time features. "Owner" i is the particle whose force is returned; the partner j (particle
// or wall) gets -f_i. n points from i to j.
#pragma once
#include "kernels/contact/hertz_mindlin.hpp"
#include "kernels/contact/linear.hpp"
#include "kernels/contact/rolling_resistance.hpp"
#include "kernels/menu/features.hpp"

namespace rd::contact {

template <int D> struct Geometry {
  static constexpr int R = rot_dim(D);
  Vec<D> n;        // unit normal, owner -> partner
  double overlap;  // m, > 0 in contact
  double r_i, r_j; // radii (r_j = 0 for a wall)
  double m_c;      // effective mass, kg (the particle's mass against a wall)
  Vec<D> vrel;     // velocity of the partner's contact point relative to the owner's, m/s
  Vec<R> wrel;     // angular velocity of partner minus owner, rad/s
};

template <int D> struct History {
  static constexpr int R = rot_dim(D);
  Vec<D> shear;    // stored shear force on the owner, N
  Vec<R> rolling;  // stored rolling moment on the owner, N m
};

template <int D> struct Result {
  static constexpr int R = rot_dim(D);
  Vec<D> f_i;        // force on the owner, N
  Vec<R> t_i, t_j;   // torques on owner and partner, N m
  History<D> hist;   // updated history
  double energy;     // stored elastic energy (normal + shear + rolling), J
  // J dissipated this step. The dashpots' (normal, shear) are the first half of F_d . v_rel(t) dt, with the
  // half-step relative velocity this evaluation sees: velocity Verlet's full-step velocity is the mean of the
  // half steps on either side, so the caller books the second half at the next evaluation from dash_n, dash_t
  // (contact::pending_dashpot_loss). Slip and rolling losses are complete: their springs' trapezoid already is
  // the work at full-step velocities.
  double loss_normal, loss_shear, loss_slip, loss_rolling;
  double dash_n;     // dissipative part of the normal force (dashpot, or the no-tension cut), N, repulsive > 0
  Vec<D> dash_t;     // tangential dashpot force on the owner, N
  double f_normal;   // total normal force, N
  double f_elastic;  // its spring part, N (W'(overlap): polygons' flat contacts scale Geom::dl by it)
};

// The second half of the previous evaluation's dashpot losses, with this evaluation's relative velocity
// (the next half step). n, vrel as in Geometry; the previous dash_n, dash_t.
template <int D>
KOKKOS_FORCEINLINE_FUNCTION void pending_dashpot_loss(double dash_n, const Vec<D>& dash_t, const Vec<D>& n, const Vec<D>& vrel, double dt, double& normal,
                                                      double& shear) {
  const double vn = dot(vrel, n);
  normal += 0.5 * dash_n * (-vn) * dt;
  shear += 0.5 * dot(dash_t, vrel - vn * n) * dt;
}

// The normal dashpot's coefficient (N s/m) that evaluate() gives contact g (polygons' rocking dashpot scales it).
template <int D> KOKKOS_FORCEINLINE_FUNCTION double normal_dashpot(const ContactParams& p, const Geometry<D>& g, double thickness) {
  double kn = 0.0, ks = 0.0;
  if (p.model == NormalModel::hertz_mindlin) {
    const double r_bar = g.r_j > 0.0 ? g.r_i * g.r_j / (g.r_i + g.r_j) : g.r_i;
    kn = hertz_normal(p, r_bar, g.m_c, g.overlap, 0.0, ks).k_tangent;
  } else {
    double A, L;
    modulus_geometry<D>(g.r_i, g.r_j, thickness, A, L);
    linear_stiffness(p, A, L, kn, ks);
  }
  return dashpot_coefficient(p, true, kn, g.m_c);
}

// energy = false: the stored energy and the losses are left zero (the run keeps no energy balance).
template <int D, class F>
KOKKOS_FORCEINLINE_FUNCTION Result<D> evaluate(const ContactParams& p, const Geometry<D>& g, const History<D>& h, double thickness, double dt,
                                               bool energy = true) {
  constexpr int R = rot_dim(D);
  Result<D> out;
  const double r_bar = g.r_j > 0.0 ? g.r_i * g.r_j / (g.r_i + g.r_j) : g.r_i;
  const double vn = dot(g.vrel, g.n);
  const double overlap_rate = -vn;
  NormalResult nr;
  double kn = 0.0, ks = 0.0;
  if (p.model == NormalModel::hertz_mindlin) {
    nr = hertz_normal(p, r_bar, g.m_c, g.overlap, overlap_rate, ks);
    kn = nr.k_tangent;
  } else {
    double A, L;
    modulus_geometry<D>(g.r_i, g.r_j, thickness, A, L);
    linear_stiffness(p, A, L, kn, ks);
    nr = linear_normal(p, kn, g.m_c, g.overlap, overlap_rate);
  }
  out.f_normal = nr.f_total;
  out.f_elastic = nr.f_elastic;
  out.dash_n = nr.f_total - nr.f_elastic;
  out.loss_normal = 0.5 * out.dash_n * overlap_rate * dt;
  const Vec<D> vt = g.vrel - vn * g.n;
  const double limit = p.mu * (p.friction_on_total_normal ? compat::fabs(nr.f_total) : nr.f_elastic);
  ShearResult<D> sr;
  if constexpr (F::history) {
    sr = shear_spring<D>(p, h.shear, g.n, vt, ks, g.m_c, limit, dt, energy);
  } else {
    sr = shear_viscous<D>(p, vt, ks, g.m_c, limit, dt);
  }
  out.hist.shear = sr.spring;
  out.loss_shear = 0.5 * sr.dashpot_loss;
  out.dash_t = sr.total - sr.spring;
  out.loss_slip = sr.slip_loss;
  out.energy = nr.energy + sr.energy;
  out.f_i = (-nr.f_total) * g.n + sr.total;
  out.t_i = Vec<R>::zero();
  out.t_j = Vec<R>::zero();
  out.hist.rolling = Vec<R>::zero();
  out.loss_rolling = 0.0;
  if constexpr (F::rotation) {
    // Branch vectors to the contact point at the middle of the overlap; only the shear part gives torque.
    const Vec<R> ns = cross(g.n, sr.total);
    out.t_i = (g.r_i - 0.5 * g.overlap) * ns;
    if (g.r_j > 0.0) out.t_j = (g.r_j - 0.5 * g.overlap) * ns;
    if constexpr (F::rolling) {
      const RollingResult<R> rr =
          rolling_spring<D, R>(h.rolling, g.n, bending_part(g.wrel, g.n), ks, r_bar, p.mu_r, nr.f_elastic, dt, energy);
      out.hist.rolling = rr.moment;
      out.t_i += rr.moment;
      out.t_j -= rr.moment;
      out.loss_rolling = rr.slip_loss;
      out.energy += rr.energy;
    }
  }
  return out;
}

}  // namespace rd::contact
