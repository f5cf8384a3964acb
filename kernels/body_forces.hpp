// Body forces on one particle, applied by the gather after its contacts: gravity, then PFC's local damping
// (which needs the particle's total force, so it comes last). Device functions over values, no arrays.
#pragma once
#include "kernels/state.hpp"

namespace rd {

// Gravity on a particle whose translation is not prescribed.
template <int D> KOKKOS_FORCEINLINE_FUNCTION void add_gravity(Vec<D>& fs, double m, double g0, double g1, double g2) {
  fs[0] += m * g0;
  fs[1] += m * g1;
  if (D == 3) fs[D - 1] += m * g2;
}

// PFC local damping: each component of the force (torque) is reduced by alpha |F| against the velocity
// (angular velocity) of the half step; returns the damping force (torque) it added. Its work is the caller's:
// it needs the full-step velocity, which the total force gives (gather.hpp).
template <int N, class Vel> KOKKOS_FORCEINLINE_FUNCTION Vec<N> local_damping(Vec<N>& fs, const Vel& vel, double alpha) {
  Vec<N> fd;
  for (int d = 0; d < N; ++d) {
    const double df = alpha * compat::fabs(fs[d]);
    const double vd = vel(d);
    fd[d] = vd > 0.0 ? -df : (vd < 0.0 ? df : 0.0);
    fs[d] += fd[d];
  }
  return fd;
}

}  // namespace rd
