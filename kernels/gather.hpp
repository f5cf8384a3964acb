// The gather: per particle, the sum of its pair results (in its incidence row's order, by partner id), then its
// wall contacts (wall_contacts.hpp, in wall order), then gravity and local damping (body_forces.hpp), into f and
// t; and its energy channels. No floating-point atomics: bitwise the same for any thread count.
//
// Clump pebbles (kFlagPebble) get neither: their body takes gravity and local damping on its resultant
// (kernels/bodies.hpp, body_reduce, after the gather).
#pragma once
#include "kernels/body_forces.hpp"
#include "kernels/state.hpp"
#include "kernels/wall_contacts.hpp"

namespace rd {

template <int D, class Space, class F> void gather(EngineData<D, Space, F>& e, double dt) {
  using Policy = typename ViewTypes<D, Space>::Policy;
  constexpr int R = rot_dim(D);
  [[maybe_unused]] constexpr int kTi = ViewTypes<D, Space>::kTi, kTj = ViewTypes<D, Space>::kTj;
  auto x = e.p.x, v = e.p.v, f = e.p.f;
  auto w = e.p.w, t = e.p.t;
  auto rad = e.p.radius, mass = e.p.mass, inertia = e.p.inertia;
  auto flags = e.p.flags;
  auto ip = e.pairs.inc_ptr;
  auto inc = e.pairs.inc;
  auto pr = e.pairs.result;
  auto aux = e.pairs.aux;
  auto acc = e.p.acc;
  auto we = e.p.wall_e;
  const WallContactKernel<D, Space, F> walls(e);
  const double alpha = e.alpha;
  const double g0 = e.gravity[0], g1 = e.gravity[1], g2 = e.gravity[2];
  const bool energy = e.cfg.track_energy;
  Kokkos::parallel_for(
      "rd::gather", Policy(0, e.p.n), KOKKOS_LAMBDA(const long long p) {
        (void)inertia;  // nvcc: an extended lambda may not first-capture a variable inside if constexpr
        Vec<D> fs = Vec<D>::zero();
        Vec<R> ts = Vec<R>::zero();
        double loss[kChannels] = {0, 0, 0, 0, 0, 0};
        for (int s = ip(p); s < ip(p + 1); ++s) {
          const int c = inc(s);
          const int k = c >> 1;
          if (c & 1) {  // p is the partner: the force on it is minus the owner's
            fs -= load<D>(pr, k);
            if constexpr (F::rotation) ts += load_at<R, kTj>(pr, k);
          } else {
            fs += load<D>(pr, k);
            if constexpr (F::rotation) ts += load_at<R, kTi>(pr, k);
          }
          if (energy) {  // each of the pair's two particles books half of its losses
            loss[kLossNormal] += 0.5 * aux(k, kAuxNormal);
            loss[kLossShear] += 0.5 * aux(k, kAuxShear);
            loss[kLossFriction] += 0.5 * aux(k, kAuxSlip);
            loss[kLossRolling] += 0.5 * aux(k, kAuxRolling);
          }
        }
        const Vec<D> xp = load<D>(x, p), vp = load<D>(v, p);
        double wall_energy = 0.0;
        walls.add(p, xp, vp, w, rad(p), dt, fs, ts, loss, wall_energy);
        const unsigned fl = flags(p);
        if (!(fl & (kFlagFixed | kFlagPebble))) add_gravity<D>(fs, mass(p), g0, g1, g2);
        if (alpha > 0.0 && !(fl & kFlagPebble)) {
          // its loss is -F_d . v dt at the full-step velocity, which the second half-kick will give from the total
          // force (velocity Verlet: a force's work over a step is F . v_full dt)
          // (a prescribed motion, fixed or rotation-locked, takes no work from it)
          const Vec<D> fd = local_damping<D>(fs, [&](int d) { return vp[d]; }, alpha);
          if (!(fl & kFlagFixed)) loss[kLossLocal] -= dot(fd, vp + (0.5 * dt / mass(p)) * fs) * dt;
          if constexpr (F::rotation) {
            const Vec<R> td = local_damping<R>(ts, [&](int d) { return w(p, d); }, alpha);
            if (!(fl & kFlagNoRotation)) loss[kLossLocal] -= dot(td, load<R>(w, p) + (0.5 * dt / inertia(p)) * ts) * dt;
          }
        }
        store<D>(f, p, fs);
        store<R>(t, p, ts);
        if (energy) {
          for (int c = 0; c < kChannels; ++c) acc(p, c) += loss[c];
          we(p) = wall_energy;
        }
      });
}

}  // namespace rd
