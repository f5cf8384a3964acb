// Hertz-Mindlin (3D): F_n = 4/3 E* sqrt(R*) delta^1.5, tangent stiffnesses S_n = 2 E* sqrt(R* delta),
// k_t = 8 G* sqrt(R* delta); dashpots as LIGGGHTS/EDEM (Tsuji et al. 1992): c_n = 2 sqrt(5/6) beta_n sqrt(S_n m*),
// c_t = 2 sqrt(5/6) beta_s sqrt(k_t m*), or gamma m* (linear.hpp's dashpot_coefficient). The tangential spring is
// the same incremental Coulomb spring as the linear model, with k_t.
#pragma once
#include "kernels/contact/linear.hpp"

namespace rd::contact {

KOKKOS_FORCEINLINE_FUNCTION NormalResult hertz_normal(const ContactParams& p, double r_eff, double m_c, double overlap, double overlap_rate,
                                                 double& kt) {
  NormalResult r;
  const double a = compat::sqrt(r_eff * overlap);  // contact radius
  const double kh = (4.0 / 3.0) * p.e_eff * compat::sqrt(r_eff);
  r.f_elastic = kh * overlap * compat::sqrt(overlap);
  r.k_tangent = 2.0 * p.e_eff * a;
  r.energy = 0.4 * r.f_elastic * overlap;
  kt = 8.0 * p.g_eff * a;
  r.f_total = r.f_elastic + dashpot_coefficient(p, true, r.k_tangent, m_c) * overlap_rate;
  if (no_tension(p) && r.f_total < 0.0) r.f_total = 0.0;
  return r;
}

}  // namespace rd::contact
