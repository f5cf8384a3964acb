// Velocity Verlet for the particles: the first half-kick and the drift (with check: how long every particle can
// still move before it has moved half the skin since the last list build, which schedules the next check and
// rebuild; engine_impl.hpp), and the second half-kick.
// Fixed particles keep their velocity; rotation-locked ones their angular velocity (zero). Clump pebbles are
// moved by their body (kernels/bodies.hpp) before the first half: here only their displacement is measured.
// Touches Particles' x, v, w only.
#pragma once
#include "kernels/state.hpp"

namespace rd {

// The displacement check's least time of particle i: how long it, at twice its speed and twice its acceleration now,
// takes to have moved `half` since the list's build, given its squared displacement d2 since then:
// 2 r / (sqrt(v'^2 + 2 a' r) + v') with v' = 2|v|, a' = 2|f|/m (a pebble: its body's, turn's and centripetal
// acceleration at the pebble), r = half - sqrt(d2); -1 when it has already moved more than half; 1e300 at rest.
template <int D, class Space, class F> struct SafeTime {
  using T = ViewTypes<D, Space>;
  typename T::VD v, f;
  typename T::template V1<double> mass;
  typename T::template V1<unsigned> flags;
  typename T::template V1<int> body;
  typename T::VD off;
  decltype(Bodies<D, Space>::f) bf;
  decltype(Bodies<D, Space>::t) bt, bw;  // (R components: not bf's type in 2D)
  decltype(Bodies<D, Space>::inertia) b_inertia;
  decltype(Bodies<D, Space>::mass) b_mass;
  double half;
  SafeTime(const EngineData<D, Space, F>& e, double h)
      : v(e.p.v), f(e.p.f), mass(e.p.mass), flags(e.p.flags), body(e.p.body), off(e.p.offset), bf(e.bodies.f), bt(e.bodies.t),
        bw(e.bodies.w), b_inertia(e.bodies.inertia), b_mass(e.bodies.mass), half(h) {}
  KOKKOS_INLINE_FUNCTION double operator()(const long long i, const double d2) const {
    const unsigned fl = flags(i);
    double v2 = 0.0, f2 = 0.0;
    for (int d = 0; d < D; ++d) {
      v2 += v(i, d) * v(i, d);
      f2 += f(i, d) * f(i, d);
    }
    // (a fixed particle's velocity is prescribed: no acceleration)
    double a = (fl & kFlagFixed) ? 0.0 : compat::sqrt(f2) / mass(i);
    if (fl & kFlagPebble) {
      const int b = body(i);
      double F2 = 0.0, T2 = 0.0, W2 = 0.0, o2 = 0.0, imin = 1e300;
      for (int d = 0; d < D; ++d) {
        F2 += bf(b, d) * bf(b, d);
        o2 += off(i, d) * off(i, d);
      }
      for (int d = 0; d < rot_dim(D); ++d) {
        T2 += bt(b, d) * bt(b, d);
        W2 += bw(b, d) * bw(b, d);
      }
      for (int c = 0; c < 3; ++c)
        if (b_inertia(b, c) > 0.0 && b_inertia(b, c) < imin) imin = b_inertia(b, c);
      const double ro = compat::sqrt(o2);
      a = compat::sqrt(F2) / b_mass(b) + compat::sqrt(T2) / imin * ro + W2 * ro;
    }
    if (d2 > half * half) return -1.0;  // past the half already (the test a check every step makes)
    const double vm = 2.0 * compat::sqrt(v2), am = 2.0 * a;
    const double room = half - compat::sqrt(d2);
    // the root of v' t + a' t^2 / 2 = room in the form without cancellation
    const double den = compat::sqrt(vm * vm + 2.0 * am * room) + vm;
    return den > 0.0 ? 2.0 * room / den : 1e300;
  }
};

// The first half-kick and the drift. With check: the least SafeTime over the particles after the drift, returned,
// or, with `into` (the deferred schedule, engine_impl.hpp step_begin_deferred), left in that view where the space
// computes and 0 returned. Without check: 0, and no result crosses to the host.
template <int D, class Space, class F>
double integrate_first_half(EngineData<D, Space, F>& e, bool check, double half,
                            const Kokkos::View<double, typename Space::memory_space>* into = nullptr) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  auto x = e.p.x, v = e.p.v, f = e.p.f, xr = e.pairs.xref;
  auto w = e.p.w, t = e.p.t;
  auto mass = e.p.mass, inertia = e.p.inertia;
  auto flags = e.p.flags;
  const double dt = e.cfg.dt;
  auto angle = e.p.angle;  // polygons' orientation (empty without them)
  const bool poly = e.p.has_polygons();
  // the kick and drift of particle i; its squared displacement since the build
  auto kick_drift = KOKKOS_LAMBDA(const long long i) {
    // nvcc: an extended lambda may not first-capture a variable inside if constexpr
    (void)w;
    (void)t;
    (void)inertia;
    (void)angle;
    (void)poly;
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
      if (poly) angle(i) += dt * w(i, 0);  // (2D only: polygons are)
    }
    return d2;
  };
  if (!check) {
    Kokkos::parallel_for("rd::integrate_first_half", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i) { (void)kick_drift(i); });
    return 0.0;
  }
  const SafeTime<D, Space, F> safe(e, half);
  auto least_time = KOKKOS_LAMBDA(const long long i, double& t_min) {
    const double ti = safe(i, kick_drift(i));
    if (ti < t_min) t_min = ti;
  };
  if (into) {
    Kokkos::parallel_reduce("rd::integrate_first_half", Policy(0, e.p.n), least_time, Kokkos::Min<double, typename Space::memory_space>(*into));
    return 0.0;
  }
  double least = 1e300;
  Kokkos::parallel_reduce("rd::integrate_first_half", Policy(0, e.p.n), least_time, Kokkos::Min<double>(least));
  return least;
}

// A list build's own check (the deferred schedule), at the positions it was built at (no displacement yet), left in
// `into` where the space computes.
template <int D, class Space, class F>
void displacement_check_into(const EngineData<D, Space, F>& e, double half, const Kokkos::View<double, typename Space::memory_space>& into) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  const SafeTime<D, Space, F> safe(e, half);
  Kokkos::parallel_reduce(
      "rd::displacement_check", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long i, double& t_min) {
        const double ti = safe(i, 0.0);
        if (ti < t_min) t_min = ti;
      },
      Kokkos::Min<double, typename Space::memory_space>(into));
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
