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
// (angular velocity); the work it takes goes to loss (J, this step).
template <int N, class Vel> KOKKOS_FORCEINLINE_FUNCTION void local_damping(Vec<N>& fs, const Vel& vel, double alpha, double dt, double& loss) {
  for (int d = 0; d < N; ++d) {
    const double df = alpha * compat::fabs(fs[d]);
    const double vd = vel(d);
    fs[d] -= vd > 0.0 ? df : (vd < 0.0 ? -df : 0.0);
    loss += df * compat::fabs(vd) * dt;
  }
}

}  // namespace rd
