// Linear contact law as PFC defines it (docs: shared notes "contact-models.md"): normal spring, dashpots with
// modes 0-3, incremental Coulomb shear spring. Pure device functions over one contact; the pair loop is in
// kernels/pair_forces.hpp, the wall contacts in kernels/wall_contacts.hpp.
#pragma once
#include "kernels/contact/params.hpp"
#include "kernels/vec.hpp"

namespace rd::contact {

KOKKOS_FORCEINLINE_FUNCTION bool no_tension(const ContactParams& p) { return (p.dashpot_mode & 1) != 0; }
KOKKOS_FORCEINLINE_FUNCTION bool no_shear_dashpot_sliding(const ContactParams& p) { return (p.dashpot_mode & 2) != 0; }

struct NormalResult {
  double f_elastic;  // spring part, N (>= 0)
  double f_total;    // spring + dashpot after the dashpot mode's clipping, N
  double k_tangent;  // dF_elastic/d(overlap), N/m: what the shear stiffness and time step scale with
  double energy;     // energy stored in the normal spring, J
};

// Contact-plane geometry for PFC's deformability rule: 2D A = 2 min(R1,R2) t, 3D A = pi min(R1,R2)^2;
// L = R1 + R2 (pair) or R (wall, pass r_j = 0).
template <int D> KOKKOS_FORCEINLINE_FUNCTION void modulus_geometry(double r_i, double r_j, double thickness, double& A, double& L) {
  const double rmin = (r_j > 0.0 && r_j < r_i) ? r_j : r_i;
  A = (D == 2) ? 2.0 * rmin * thickness : 3.14159265358979323846 * rmin * rmin;
  L = r_i + r_j;
}

KOKKOS_FORCEINLINE_FUNCTION void linear_stiffness(const ContactParams& p, double A, double L, double& kn, double& ks) {
  if (p.stiffness_from_modulus) {
    kn = A * p.emod / L;
    ks = kn / p.kappa;
  } else {
    kn = p.kn;
    ks = p.ks;
  }
}

// sqrt(5/6): Tsuji et al. (1992)'s factor of both Hertz-Mindlin dashpots (EDEM, LIGGGHTS).
constexpr double kSqrtFiveSixths = 0.91287092917527685;

// Dashpot coefficient c (N s/m) for (tangent) stiffness k and effective mass m_c: gamma m_c (per-mass form), or
// 2 beta sqrt(k m_c) for the linear law and 2 sqrt(5/6) beta sqrt(k m_c) for Hertz-Mindlin, normal and shear
// alike (k = S_n = 2 E* a or S_t = 8 G* a). The one definition the laws and the time-step estimate use.
KOKKOS_FORCEINLINE_FUNCTION double dashpot_coefficient(const ContactParams& p, bool normal, double k, double m_c) {
  if (p.damping == DampingForm::per_mass) return (normal ? p.gamma_n : p.gamma_t) * m_c;
  const double beta = normal ? p.beta_n : p.beta_s;
  return 2.0 * (p.model == NormalModel::hertz_mindlin ? kSqrtFiveSixths * beta : beta) * compat::sqrt(m_c * k);
}

// overlap > 0, overlap_rate = d(overlap)/dt (> 0 approaching).
KOKKOS_FORCEINLINE_FUNCTION NormalResult linear_normal(const ContactParams& p, double kn, double m_c, double overlap, double overlap_rate) {
  NormalResult r;
  r.f_elastic = kn * overlap;
  r.k_tangent = kn;
  r.energy = 0.5 * kn * overlap * overlap;
  r.f_total = r.f_elastic + dashpot_coefficient(p, true, kn, m_c) * overlap_rate;
  if (no_tension(p) && r.f_total < 0.0) r.f_total = 0.0;
  return r;
}

template <int D> struct ShearResult {
  Vec<D> spring;      // new stored shear force on the owner, N
  Vec<D> total;       // spring + dashpot, N
  double slip_loss;   // energy dissipated by sliding this step, J
  double dashpot_loss;// energy dissipated by the shear dashpot this step, J
  double energy;      // energy stored in the shear spring, J
  bool sliding;
};

// Energy lost in one step by an incremental spring whose new value was capped: the work put in over the
// step, (F_old + F_new)/2 . (displacement step), minus the change of stored energy; zero when not capped.
// (The trial value's energy would over-count: the capped force, not the trial one, does the work.)
template <int N> KOKKOS_FORCEINLINE_FUNCTION double capped_spring_loss(const Vec<N>& old, const Vec<N>& capped, const Vec<N>& step, double k) {
  return (dot(old + capped, step) - norm2(capped) + norm2(old)) / (2.0 * k);
}

// Rotate a stored tangential vector into the current contact plane, keeping its magnitude (LAMMPS/PFC).
template <int D> KOKKOS_FORCEINLINE_FUNCTION Vec<D> rotate_into_plane(const Vec<D>& s, const Vec<D>& n) {
  const double before = norm2(s);
  if (before == 0.0) return s;
  Vec<D> r = s - dot(s, n) * n;
  const double after = norm2(r);
  return after > 0.0 ? compat::sqrt(before / after) * r : Vec<D>::zero();
}

// Incremental shear spring with Coulomb limit: spring_old is the stored force on the owner; vt the
// tangential velocity of the partner relative to the owner at the contact point; limit = mu x normal force.
// energy = false skips the stored energy and the losses (left zero): the divisions they need are on every contact.
template <int D>
KOKKOS_FORCEINLINE_FUNCTION ShearResult<D> shear_spring(const ContactParams& p, const Vec<D>& spring_old, const Vec<D>& n, const Vec<D>& vt,
                                                   double ks, double m_c, double limit, double dt, bool energy) {
  ShearResult<D> r;
  const Vec<D> old = rotate_into_plane(spring_old, n);
  const Vec<D> step = (ks * dt) * vt;
  Vec<D> trial = old + step;
  const double t2 = norm2(trial);
  r.sliding = t2 > limit * limit;
  r.slip_loss = 0.0;
  if (r.sliding) {
    const double tn = compat::sqrt(t2);
    trial = (limit / tn) * trial;
    if (energy && ks > 0.0) r.slip_loss = capped_spring_loss(old, trial, step, ks);
  }
  r.spring = trial;
  r.energy = energy && ks > 0.0 ? norm2(trial) / (2.0 * ks) : 0.0;
  Vec<D> dash = dashpot_coefficient(p, false, ks, m_c) * vt;
  if (r.sliding && no_shear_dashpot_sliding(p)) dash = Vec<D>::zero();
  r.dashpot_loss = energy ? dot(dash, vt) * dt : 0.0;
  r.total = trial + dash;
  return r;
}

// Without tangential history: a viscous tangential force capped by Coulomb (LAMMPS gran/hooke).
template <int D>
KOKKOS_FORCEINLINE_FUNCTION ShearResult<D> shear_viscous(const ContactParams& p, const Vec<D>& vt, double ks, double m_c, double limit, double dt) {
  ShearResult<D> r;
  Vec<D> f = dashpot_coefficient(p, false, ks, m_c) * vt;
  const double f2 = norm2(f);
  r.sliding = f2 > limit * limit;
  if (r.sliding) f = (limit / compat::sqrt(f2)) * f;
  r.spring = Vec<D>::zero();
  r.total = f;
  r.slip_loss = 0.0;
  r.dashpot_loss = dot(f, vt) * dt;
  r.energy = 0.0;
  return r;
}

}  // namespace rd::contact
