// Velocity Verlet for the particles: the first half-kick and the drift (returning the largest squared
// displacement since the last list build, which decides the next rebuild), and the second half-kick.
// Fixed particles keep their velocity; rotation-locked ones their angular velocity (zero). Clump pebbles are
// moved by their body (kernels/bodies.hpp) before the first half: here only their displacement is measured.
// Touches Particles' x, v, w only.
#pragma once
#include "kernels/state.hpp"

namespace rd {

template <int D, class Space, class F> double integrate_first_half(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x, v = e.p.v, f = e.p.f, xr = e.pairs.xref;
  auto w = e.p.w, t = e.p.t;
  auto mass = e.p.mass, inertia = e.p.inertia;
  auto flags = e.p.flags;
  const double dt = e.cfg.dt;
  double max2 = 0.0;
  Kokkos::parallel_reduce(
      "rd::integrate_first_half", Policy(0, e.p.n),
      KOKKOS_LAMBDA(const long long i, double& m2) {
        // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        (void)w;
        (void)t;
        (void)inertia;
        const unsigned fl = flags(i);
        const double hm = (fl & kFlagFixed) ? 0.0 : 0.5 * dt / mass(i);
        const bool free = !(fl & kFlagPebble);
        double d2 = 0.0;
        for (int d = 0; d < D; ++d) {
          if (free) {
            v(i, d) += hm * f(i, d);
            x(i, d) += dt * v(i, d);
          }
          d2 += (x(i, d) - xr(i, d)) * (x(i, d) - xr(i, d));
        }
        if constexpr (F::rotation) {
          if (!(fl & (kFlagNoRotation | kFlagPebble))) {
            const double hi = 0.5 * dt / inertia(i);
            for (int d = 0; d < rot_dim(D); ++d) w(i, d) += hi * t(i, d);  // (nvcc: no local constexpr inside if constexpr)
          }
        }
        if (d2 > m2) m2 = d2;
      },
      Kokkos::Max<double>(max2));
  return max2;
}

template <int D, class Space, class F> void integrate_second_half(EngineData<D, Space, F>& e) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto v = e.p.v, f = e.p.f;
  auto w = e.p.w, t = e.p.t;
  auto mass = e.p.mass, inertia = e.p.inertia;
  auto flags = e.p.flags;
  const double dt = e.cfg.dt;
  Kokkos::parallel_for(
      "rd::integrate_second_half", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) {
        (void)w;  // see integrate_first_half
        (void)t;
        (void)inertia;
        const unsigned fl = flags(i);
        if (!(fl & (kFlagFixed | kFlagPebble))) {
          const double hm = 0.5 * dt / mass(i);
          for (int d = 0; d < D; ++d) v(i, d) += hm * f(i, d);
        }
        if constexpr (F::rotation) {
          if (!(fl & (kFlagNoRotation | kFlagPebble))) {
            const double hi = 0.5 * dt / inertia(i);
            for (int d = 0; d < rot_dim(D); ++d) w(i, d) += hi * t(i, d);  // (nvcc: no local constexpr inside if constexpr)
          }
        }
      });
}

}  // namespace rd
