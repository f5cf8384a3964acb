// Rolling-resistance linear model (seed 001 eq. 1-7, Ai et al. 2011): an incremental rolling spring
// k_r = k_s R_bar^2 on the relative bend rotation, capped at |M_r| <= mu_r R_bar F_n (elastic normal force).
#pragma once
#include "kernels/contact/linear.hpp"

namespace rd::contact {

template <int R> struct RollingResult {
  Vec<R> moment;     // new stored rolling moment on the owner, N m
  double slip_loss;  // J dissipated this step by exceeding the limit
  double energy;     // J stored in the rolling spring
};

// wrel_bend = bending part of (w_partner - w_owner); n the contact normal (used in 3D only). energy = false: no
// stored energy or loss (left zero).
template <int D, int R>
KOKKOS_FORCEINLINE_FUNCTION RollingResult<R> rolling_spring(const Vec<R>& moment_old, const Vec<D>& n, const Vec<R>& wrel_bend, double ks,
                                                       double r_bar, double mu_r, double f_elastic, double dt,
                                                       bool energy) {
  RollingResult<R> r;
  const double kr = ks * r_bar * r_bar;
  Vec<R> old = moment_old;
  if constexpr (R == 3) old = rotate_into_plane(moment_old, n);
  const Vec<R> step = (kr * dt) * wrel_bend;
  Vec<R> m = old + step;
  const double limit = mu_r * r_bar * f_elastic;
  const double m2 = norm2(m);
  r.slip_loss = 0.0;
  if (m2 > limit * limit) {
    m = (limit / compat::sqrt(m2)) * m;
    if (energy && kr > 0.0) r.slip_loss = capped_spring_loss(old, m, step, kr);
  }
  r.moment = m;
  r.energy = energy && kr > 0.0 ? norm2(m) / (2.0 * kr) : 0.0;
  return r;
}

}  // namespace rd::contact
